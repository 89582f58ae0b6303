"""The push matrix as a heat map (needs matplotlib): rows the timings, columns the directions.

One panel per matrix given, on a shared colour scale, so today's controller and a new one
can sit side by side; each cell is annotated with its Δv [m/s] (``†``: a weaker check
fell; ``≥``: nothing tried fell). ``python -m sim.bench.matrix_plot A.json [B.json ...]
--out FILE.png`` draws the JSON files ``python -m sim robustness --matrix --json`` wrote.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from sim.bench.push_matrix import DIRECTIONS, TIMINGS


def grid(rows: list[dict]) -> tuple[list[str], list[str], np.ndarray]:
    """(timings, directions, Δv array) of a matrix's rows; NaN where a cell is missing."""
    timings = [t for t in TIMINGS if any(r["timing"] == t for r in rows)]
    directions = [d for d in DIRECTIONS if any(r["direction"] == d for r in rows)]
    values = np.full((len(timings), len(directions)), np.nan)
    for row in rows:
        values[timings.index(row["timing"]), directions.index(row["direction"])] = row[
            "survived_dv_m_s"
        ]
    return timings, directions, values


def draw(matrices: list[tuple[str, list[dict], float]], out: Path) -> Path:
    """Write the heat maps of ``matrices``, each (title, rows, the top Δv tried), to ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grids = [grid(rows) for _, rows, _ in matrices]
    top = max(high for _, _, high in matrices)  # one scale: the top Δv tried
    figure, axes = plt.subplots(
        1, len(matrices), figsize=(7.5 * len(matrices), 3.6), squeeze=False, layout="constrained"
    )
    image = None
    for ax, (title, rows, high), (timings, directions, values) in zip(
        axes[0], matrices, grids, strict=True
    ):
        image = ax.imshow(values, cmap="viridis", vmin=0.0, vmax=top, aspect="auto")
        ax.set_xticks(
            range(len(directions)), [d.replace("-", "-\n") for d in directions], fontsize=8
        )
        ax.set_yticks(range(len(timings)), timings, fontsize=8)
        ax.set_title(title, fontsize=10)
        for row in rows:
            i, j = timings.index(row["timing"]), directions.index(row["direction"])
            text = ("≥" if row["failed_dv_m_s"] >= high else "") + f"{values[i, j]:.3f}"
            text += "†" if row["weaker_fell_dv_m_s"] else ""
            light = values[i, j] < 0.6 * top
            ax.text(
                j,
                i,
                text,
                ha="center",
                va="center",
                fontsize=8,
                color="white" if light else "black",
            )
    figure.colorbar(image, ax=axes[0].tolist(), label="largest Δv survived [m/s]")
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    plt.close(figure)
    return out


def main(argv: list[str] | None = None) -> int:
    """Draw the matrices of JSON files side by side."""
    parser = argparse.ArgumentParser(prog="python -m sim.bench.matrix_plot", description=__doc__)
    parser.add_argument("json", type=Path, nargs="+", help="matrix JSON files")
    parser.add_argument("--out", type=Path, required=True, help="the PNG to write")
    parser.add_argument(
        "--label",
        action="append",
        default=[],
        help="a panel's title, once per JSON file in order (default: the file's own label, "
        "which reads 'default controller' for any run without --control)",
    )
    args = parser.parse_args(argv)
    if args.label and len(args.label) != len(args.json):
        parser.error(f"{len(args.label)} --label for {len(args.json)} JSON files")
    matrices = []
    for i, path in enumerate(args.json):
        data = json.loads(path.read_text())
        title = args.label[i] if args.label else data["label"]
        matrices.append((title, data["cells"], data["high_m_s"]))
    print(draw(matrices, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
