"""The report: the tables, figures, REPRODUCTION.md and README blocks the notebooks draw from data/.

It reads results and evaluates saved models; it never trains (the import-linter contract
``report-never-trains`` in ``.importlinter`` says so). A missing run is an error naming the command that makes it.
"""
