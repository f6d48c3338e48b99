"""Apply the screen's pre-declared rule and write the confirmation profile (issue 12; docs/decisions.md).

Usage: python scripts/choose_ad_variants.py [--data-dir data] [--write]
Prints the screen's ranking and the chosen variant(s); with --write, writes
shadowrl/experiments/profiles/ad_confirm.yaml (refuses to overwrite one that exists). Reads files; never trains.
"""

from __future__ import annotations

import argparse
import os
import sys

import yaml

from shadowrl import screening
from shadowrl.experiments import profiles


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-dir", default="data")
    parser.add_argument("--study", default=screening.SCREEN_PROFILE)
    parser.add_argument("--write", action="store_true", help="write the ad_confirm profile")
    args = parser.parse_args(argv)
    prof = profiles.load(args.study)
    table, note, study_df = screening.study_summary(prof, args.data_dir)
    print(note)
    print(table[screening.SUMMARY_COLUMNS].to_markdown(index=False))
    try:
        chosen = screening.choose(table)
    except ValueError as exc:
        print(f"\nno choice yet: {exc}", file=sys.stderr)
        print(f"{screening.core_hours_note(prof, args.data_dir, table)}", file=sys.stderr)
        command = screening.next_command(prof, table, study_df)
        if command:
            print(f"next runs of the staged screen:\n  {command} --workers 2", file=sys.stderr)
        return 1
    if not chosen:
        print("\nno variant qualifies: that is the screen's result (docs/decisions.md); nothing to confirm.")
        return 0
    print(f"\nchosen for confirmation: {', '.join(chosen)}")
    if args.write:
        path = os.path.join(profiles.PROFILE_DIR, f"{screening.CONFIRM_PROFILE}.yaml")
        if os.path.exists(path):
            print(f"{path} exists; not overwritten", file=sys.stderr)
            return 1
        with open(path, "w") as f:
            f.write("# Written by scripts/choose_ad_variants.py from the ad_screen results; the rule is in docs/decisions.md.\n")
            yaml.safe_dump(screening.confirm_profile(prof.name, chosen), f, sort_keys=False, width=120)
        print(f"wrote {path}; train it with: python -m shadowrl sweep --profile {screening.CONFIRM_PROFILE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
