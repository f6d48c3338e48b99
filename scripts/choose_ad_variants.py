"""Apply the screen's pre-declared rule: its ranking and the variant(s) it chose (issue 12; docs/decisions.md).

Feeds decision 0009 (docs/decisions/0009-agent-decision-screening.md). The screen is finished (profile `ad_screen`
is closed) and its choice is the `ad_confirm` profile, written by this script's earlier versions from the same rule.

Usage: python scripts/choose_ad_variants.py [--data-dir data]
Prints the screen's ranking and the chosen variant(s). Reads files; never trains.
"""

from __future__ import annotations

import argparse
import sys

from shadowrl.experiments import profiles
from shadowrl.report import screening


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-dir", default="data")
    parser.add_argument("--study", default=screening.SCREEN_PROFILE)
    args = parser.parse_args(argv)
    table, note, _ = screening.study_summary(profiles.load(args.study), args.data_dir)
    print(note)
    if table.empty:
        return 1
    print(screening.render_summary(table)[screening.SUMMARY_COLUMNS].to_markdown(index=False))
    chosen = screening.choose(table)
    print(f"\nchosen for confirmation: {', '.join(chosen)}" if chosen else "\nno variant qualifies: that is the screen's result (docs/decisions.md).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
