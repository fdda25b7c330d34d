"""Floor 6, one module per experiment stage of the pipeline (E1 ... E11, on our humanoid and on MyoLeg).

Each module has ``run(<the config sections it reads>, <input paths>) -> result``,
``figures(result) -> {name: figure}`` and ``save(result, <output paths>)``; its notebook
calls them in that order. Import a stage module by name (``from dpmpbkit.stages import
e5_push``): this package imports none of them, so a stage loads only what it uses.
"""
