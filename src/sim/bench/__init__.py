"""The paper's Tables 1-4 and a horizon-scaling table, measured on the LIPM.

``cases`` says what is run, ``measure`` runs it and pools the per-solve costs,
``rows`` turns the pools into the Bench JSON rows of DESIGN.md, ``report`` writes the
markdown and ``plots`` the figures. ``sim.bench.tables.main`` wires them for the command line.
"""
