"""Sweeps: many runs of varied scenarios, one Ray task each (``python -m sim sweep SPEC.toml``).

One job a module: ``spec`` reads a sweep file into run specs, ``keys`` names a run by a
hash of its full spec, ``task`` builds and runs one spec (no Ray), ``runner`` sends the
tasks to Ray and collects their rows, ``results`` appends rows to the CSV file and reads
them back to resume, ``report`` writes the markdown summary and the plot, ``cli`` is the
command line. Ray is an optional extra (``pip install -e ".[sweep]"``); only ``runner``
imports it.
"""
