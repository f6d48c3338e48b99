"""Apply the screen's pre-declared rule and write the confirmation profile (issue 12; docs/decisions.md).

Feeds docs/decisions.md ("Agent decision: screening the readings") and writes the `ad_confirm` profile.

Usage: python scripts/choose_ad_variants.py [--data-dir data] [--write | --write-leader | --next]
Prints the screen's ranking and the chosen variant(s); with --next, only the sweep command of the staged
screen's next runs (nothing once the screen is finished; scripts/run_staged_screen.sh loops on it); with --write, writes
shadowrl/experiments/profiles/ad_confirm.yaml with the choice (keeping a leader confirmed early); with
--write-leader, writes it with the current leader before the screen ends. Reads files; never trains.
"""

from __future__ import annotations

import argparse
import os
import sys

import yaml

from shadowrl.experiments import profiles
from shadowrl.report import screening, variant_confirmation


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-dir", default="data")
    parser.add_argument("--study", default=screening.SCREEN_PROFILE)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="write the ad_confirm profile with the screen's choice")
    mode.add_argument(
        "--write-leader", action="store_true", help="write the ad_confirm profile with the current leader before the screen ends (docs/decisions.md)"
    )
    mode.add_argument("--next", action="store_true", help="print only the sweep command of the staged screen's next runs")
    args = parser.parse_args(argv)
    prof = profiles.load(args.study)
    table, note, study_df = screening.study_summary(prof, args.data_dir)
    if args.next:
        command = screening.next_command(prof, table, study_df)
        if command:
            print(command)
        return 0
    print(note)
    print(screening.render_summary(table)[screening.SUMMARY_COLUMNS].to_markdown(index=False))
    path = os.path.join(profiles.PROFILE_DIR, f"{variant_confirmation.CONFIRM_PROFILE}.yaml")
    existing = list(profiles.load(path).variants) if os.path.exists(path) else []
    if args.write_leader:
        lead = screening.leader(table)
        if lead is None:
            print("\nno complete variant qualifies yet: no leader to confirm", file=sys.stderr)
            return 1
        if existing:
            print(f"{path} exists (variants: {', '.join(existing)}); not overwritten", file=sys.stderr)
            return 1
        _write(path, prof, [lead], "the screen's leader, confirmed before the screen ends")
        return 0
    try:
        chosen = screening.choose(table)
    except ValueError as exc:
        print(f"\nno choice yet: {exc}", file=sys.stderr)
        print(f"{screening.core_hours_note(prof, args.data_dir, table, study_df)}", file=sys.stderr)
        command = screening.next_command(prof, table, study_df)
        if command:
            print(f"next runs of the staged screen:\n  {command} --workers 2", file=sys.stderr)
        return 1
    if not chosen:
        print("\nno variant qualifies: that is the screen's result (docs/decisions.md); nothing to confirm.")
        return 0
    print(f"\nchosen for confirmation: {', '.join(chosen)}")
    if args.write:
        variants = variant_confirmation.confirm_variants(table, existing)
        if variants == existing:
            print(f"{path} already holds {', '.join(existing)}; nothing to write")
            return 0
        _write(
            path,
            prof,
            variants,
            "the screen's choice"
            + (f", then {', '.join(v for v in variants if v not in chosen)} (confirmed early as the leader)" if len(variants) > len(chosen) else ""),
        )
    return 0


def _write(path: str, study: profiles.Profile, variants: list[str], what: str) -> None:
    spec = variant_confirmation.confirm_profile(study.path, variants)  # checked before the file is touched
    with open(path, "w") as f:
        f.write(f"# Written by scripts/choose_ad_variants.py from the {study.name} results: {what}. The rules are in docs/decisions.md.\n")
        yaml.safe_dump(spec, f, sort_keys=False, width=120)
    print(
        f"wrote {path} ({', '.join(variants)}); train it with: python -m shadowrl sweep --profile {variant_confirmation.CONFIRM_PROFILE} --workers 2"
    )


if __name__ == "__main__":
    sys.exit(main())
