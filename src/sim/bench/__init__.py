"""The paper's Tables 1-4 and a horizon-scaling table, measured on the LIPM.

The paper, its tables and its equation numbers are described in docs/model.md.

``cases`` says what is run, ``measure`` runs it and pools the per-solve costs,
``rows`` turns the pools into the Bench JSON rows of docs/interfaces.md, ``report`` writes the
markdown and ``plots`` the figures. ``sim.bench.tables.main`` wires them for the command line.
"""
