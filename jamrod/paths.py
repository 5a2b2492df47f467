"""Where the repository keeps each kind of file; every other module takes its paths from here."""
from __future__ import annotations

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
CASES_DIR = REPO_ROOT / "cases"          # case files (TOML inputs) and sweep files
DECKS_DIR = REPO_ROOT / "decks"          # rendered decks, one folder per case (generated, checked in)
TEMPLATES_DIR = REPO_ROOT / "templates"  # Jinja2 deck templates
RUNS_DIR = REPO_ROOT / "runs"            # run folders written by `jamrod run` and `jamrod sweep`
LAUNCHER = REPO_ROOT / "build" / "liggghts-jamrod"
RESULTS_DIR = REPO_ROOT / "results"      # what the studies in studies/ write; the docs quote it
MEMBRANE_LAW = RESULTS_DIR / "membrane_law.json"  # Newton law fitted by studies/membrane_study.py
