"""Floor 4, analysis: metrics of the study (plain functions of recorded data: ``analysis.metrics``),
the PB space (PCA, Procrustes, read-off: ``analysis.pb_space``), figures, tables, the report and
the claims table. Imports config, io, robot, data and names. This package imports none of its
modules, so a stage depends only on the ones it uses."""
