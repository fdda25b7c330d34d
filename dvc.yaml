# The study as a pipeline of papermill-executed notebooks. Source notebooks (no outputs)
# are dependencies; executed copies under outputs/notebooks/ are outputs, never deps.
# Each stage lists exactly the params it reads.
vars:
  - nb: mkdir -p outputs/notebooks && papermill --kernel dpmpbkit --log-level WARNING --cwd .

stages:
  collect:
    foreach: ${collect.methods}
    do:
      cmd: >-
        ${nb} notebooks/01_collect.ipynb outputs/notebooks/01_collect_${item}.ipynb
        -p method ${item} -p out_path data/collect/${item}.npz
      deps:
        - notebooks/01_collect.ipynb
        - src/dpmpbkit/robot_model.py
        - src/dpmpbkit/sim.py
        - src/dpmpbkit/policies.py
        - src/dpmpbkit/collection.py
      params:
        - seed
        - robot
        - shoes.${collect.shoe}
        - collect.steps_per_state
        - collect.n_cnt
        - collect.c_diff_rad
        - collect.c_init_diff_rad
        - collect.theta_min_rad
        - collect.theta_max_rad
        - collect.random_step_rad
        - collect.spine_pitch_deg
        - collect.ankle_offset_deg
        - collect.shoe
      outs:
        - data/collect/${item}.npz
        - outputs/notebooks/01_collect_${item}.ipynb

  collect_summary:
    cmd: ${nb} notebooks/01_collect_summary.ipynb outputs/notebooks/01_collect_summary.ipynb
    deps:
      - notebooks/01_collect_summary.ipynb
      - src/dpmpbkit/plotting.py
      - src/dpmpbkit/metrics.py
      - data/collect
    params:
      - collect.methods
      - robot.control_period_s
    outs:
      - outputs/notebooks/01_collect_summary.ipynb
      - figures/sim_collect.png:
          cache: false
    metrics:
      - metrics/collect.json:
          cache: false
