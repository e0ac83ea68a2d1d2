"""The one reader of the scenarios' CSVs (sim/csv.hpp writes them), for the plot scripts beside it."""
import csv


def load(path):
    """Columns of a results CSV: {name: [float, ...]}."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0].keys()}
