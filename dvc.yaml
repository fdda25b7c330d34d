# The study as a pipeline of papermill-executed notebooks. Source notebooks (no outputs)
# are dependencies; executed copies under outputs/notebooks/ are outputs, never deps.
# Each stage lists exactly the params it reads, and as code its own stage module
# (src/dpmpbkit/stages/<stage>.py) and the layer folders it imports, analysis/ module by
# module (tests/pipeline/test_dvc_deps.py keeps that list true). The training runs are
# params.yaml's train_runs.
vars:
  - nb: tools/run_notebook.py  # papermill, then nbstripout of run-to-run metadata

# Figures and training curves are committed (cache: false) and declared as plots, not outs: DVC's
# run-cache keeps a stage whose uncached outputs are all metrics or plots, so a sweep's working copy
# (dpmpbkit.sweep) restores such a stage run before instead of running it. `dvc plots show` shows
# the figures as images and the held-out MSE per epoch of every training run (the stages'
# notebooks draw the training MSE beside it).

stages:
  collect:
    foreach: ${collect.methods}
    do:
      cmd: >-
        ${nb} notebooks/01_collect.ipynb outputs/notebooks/01_collect_${item}.ipynb
        -p method ${item} -p out_path data/collect/${item}.npz
      deps:
        - notebooks/01_collect.ipynb
        - tools/run_notebook.py
        - src/dpmpbkit/__init__.py
        - src/dpmpbkit/numerics.py
        - src/dpmpbkit/analysis/__init__.py
        - src/dpmpbkit/analysis/metrics.py
        - src/dpmpbkit/analysis/pb_space.py
        - src/dpmpbkit/analysis/plotting.py
        - src/dpmpbkit/analysis/tables.py
        - src/dpmpbkit/config
        - src/dpmpbkit/control
        - src/dpmpbkit/data.py
        - src/dpmpbkit/io.py
        - src/dpmpbkit/loops
        - src/dpmpbkit/robot
        - src/dpmpbkit/seeding.py
        - src/dpmpbkit/stages/__init__.py
        - src/dpmpbkit/stages/e1_collect.py
        - src/dpmpbkit/study.py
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

  collect_shoes:
    cmd: >-
      ${nb} notebooks/01_collect.ipynb outputs/notebooks/01_collect_shoes.ipynb
      -p method proposed -p experiment shoes -p out_path data/collect/shoes.npz
    deps:
      - notebooks/01_collect.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e1_collect.py
      - src/dpmpbkit/study.py
    params:
      - seed
      - robot
      - shoes
      - collect.steps_per_state
      - collect.n_cnt
      - collect.c_diff_rad
      - collect.c_init_diff_rad
      - collect.theta_min_rad
      - collect.theta_max_rad
      - shoe_experiment.train_shoes
      - shoe_experiment.postures
    outs:
      - data/collect/shoes.npz
      - outputs/notebooks/01_collect_shoes.ipynb

  collect_drawn:                      # ours (E9): body states drawn continuously (drawn_states)
    cmd: >-
      ${nb} notebooks/01_collect.ipynb outputs/notebooks/01_collect_drawn.ipynb
      -p method proposed -p experiment drawn -p out_path data/collect/drawn.npz
      -p metrics_path metrics/collect_drawn.json
    deps:
      - notebooks/01_collect.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e1_collect.py
      - src/dpmpbkit/study.py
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
      - collect.shoe
      - drawn_states
    outs:
      - data/collect/drawn.npz
      - outputs/notebooks/01_collect_drawn.ipynb
    metrics:
      - metrics/collect_drawn.json:
          cache: false

  collect_summary:
    cmd: ${nb} notebooks/01_collect_summary.ipynb outputs/notebooks/01_collect_summary.ipynb
    deps:
      - notebooks/01_collect_summary.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e1_summary.py
      - src/dpmpbkit/study.py
      - data/collect/random.npz
      - data/collect/gradual.npz
      - data/collect/proposed.npz
    params:
      - collect.methods
      - robot.control_period_s
    outs:
      - outputs/notebooks/01_collect_summary.ipynb
    plots:
      - figures/sim_collect.png:
          cache: false
    metrics:
      - metrics/collect.json:
          cache: false

  train:
    foreach: ${train_runs}
    do:
      cmd: >-
        ${nb} notebooks/02_train.ipynb outputs/notebooks/02_train_${key}.ipynb
        -p run ${key} -p data_path data/collect/${item.data}.npz
        -p model_path data/models/${key}.pt -p curve_path metrics/curves/train_${key}.csv
      deps:
        - notebooks/02_train.ipynb
        - tools/run_notebook.py
        - src/dpmpbkit/__init__.py
        - src/dpmpbkit/numerics.py
        - src/dpmpbkit/analysis/__init__.py
        - src/dpmpbkit/analysis/pb_space.py
        - src/dpmpbkit/analysis/plotting.py
        - src/dpmpbkit/analysis/tables.py
        - src/dpmpbkit/config
        - src/dpmpbkit/data.py
        - src/dpmpbkit/io.py
        - src/dpmpbkit/model
        - src/dpmpbkit/robot
        - src/dpmpbkit/seeding.py
        - src/dpmpbkit/stages/__init__.py
        - src/dpmpbkit/stages/e2_train.py
        - src/dpmpbkit/study.py
        - data/collect/${item.data}.npz
      params:
        - seed
        - model
        - train
        - train_runs
      outs:
        - data/models/${key}.pt
        - outputs/notebooks/02_train_${key}.ipynb
      plots:
        - metrics/curves/train_${key}.csv:
            cache: false
            x: epoch
            y: holdout_mse  # and train_mse: the stage's notebook draws both

  pb_map:
    cmd: ${nb} notebooks/03_pb_map.ipynb outputs/notebooks/03_pb_map.ipynb
    deps:
      - notebooks/03_pb_map.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/model
      - src/dpmpbkit/robot
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e3_pb_map.py
      - src/dpmpbkit/study.py
      - data/models/random.pt
      - data/models/gradual.pt
      - data/models/proposed.pt
      - data/models/proposed_nopb.pt
    params:
      - seed
      - collect.methods
      - train.rollout_steps_eval
    outs:
      - outputs/notebooks/03_pb_map.ipynb
    plots:
      - figures/sim_pb_map.png:
          cache: false
    metrics:
      - metrics/train.json:
          cache: false
      - metrics/pb.json:
          cache: false

  online:
    cmd: ${nb} notebooks/04_online.ipynb outputs/notebooks/04_online.ipynb
    deps:
      - notebooks/04_online.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/model
      - src/dpmpbkit/names.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e4_online.py
      - src/dpmpbkit/study.py
      - data/models/random.pt
      - data/models/gradual.pt
      - data/models/proposed.pt
    params:
      - seed
      - robot
      - shoes.${collect.shoe}
      - collect
      - online
    outs:
      - outputs/notebooks/04_online.ipynb
      - data/online/pb_trajectories.npz
    plots:
      - figures/sim_pb.png:
          cache: false
    metrics:
      - metrics/online.json:
          cache: false

  push:
    cmd: ${nb} notebooks/05_push.ipynb outputs/notebooks/05_push.ipynb
    deps:
      - notebooks/05_push.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/model
      - src/dpmpbkit/names.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e5_push.py
      - src/dpmpbkit/study.py
      - data/models/random.pt
      - data/models/gradual.pt
      - data/models/proposed.pt
    params:
      - seed
      - robot
      - shoes.${collect.shoe}
      - collect
      - online
      - control
      - push
    outs:
      - outputs/notebooks/05_push.ipynb
      - data/push
    plots:
      - figures/sim_control1.png:
          cache: false
      - figures/sim_control2.png:
          cache: false
      - figures/sim_control3.png:
          cache: false
    metrics:
      - metrics/control.json:
          cache: false
      - metrics/control_setup.json:
          cache: false

  shoes:
    cmd: ${nb} notebooks/06_shoes.ipynb outputs/notebooks/06_shoes.ipynb
    deps:
      - notebooks/06_shoes.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/model
      - src/dpmpbkit/names.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e8_shoes.py
      - data/models/shoes.pt
    params:
      - seed
      - robot
      - shoes
      - collect
      - online
      - control
      - push
      - shoe_experiment
    outs:
      - outputs/notebooks/06_shoes.ipynb
      - data/push_shoes
    plots:
      - figures/act_pb.png:
          cache: false
      - figures/act_control.png:
          cache: false
    metrics:
      - metrics/shoes.json:
          cache: false

  generalisation:                     # E9 (ours)
    cmd: ${nb} notebooks/07_generalisation.ipynb outputs/notebooks/07_generalisation.ipynb
    deps:
      - notebooks/07_generalisation.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/plotting_generalisation.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/controllers.py
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/model
      - src/dpmpbkit/parallel.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e9_generalisation.py
      - src/dpmpbkit/study.py
      - data/models/proposed.pt
      - data/models/ours.pt
      - data/models/ours_member1.pt
      - data/models/ours_member2.pt
      - metrics/control_setup.json
    params:
      - seed
      - robot
      - shoes.${collect.shoe}
      - collect
      - online
      - control
      - push
      - generalisation
    outs:
      - outputs/notebooks/07_generalisation.ipynb
      - metrics/generalisation_states.json:
          cache: false
    plots:
      - figures/sim_generalisation.png:
          cache: false
      - figures/sim_generalisation_nearest.png:
          cache: false
      - figures/sim_generalisation_bias.png:
          cache: false
    metrics:
      - metrics/generalisation.json:
          cache: false

  rate_model:                         # E10 (ours): a Proposed model at each faster control rate
    foreach:                          # model run (names.rate_model_run without "rate_") -> its index in
      15hz: {index: 1, candidate: 0}  #   control_rate.periods_s (each rate after the first whose train_epochs is
      15hz_candidate1: {index: 1, candidate: 1}   # not null) and candidate (control_rate.model_candidates of
                                      #   them per rate, other training seeds)
    do:
      cmd: >-
        ${nb} notebooks/10_rate_model.ipynb outputs/notebooks/10_rate_model_${key}.ipynb
        -p index ${item.index} -p candidate ${item.candidate} -p model_path data/models/rate_${key}.pt
        -p curve_path metrics/curves/train_rate_${key}.csv
      deps:
        - notebooks/10_rate_model.ipynb
        - tools/run_notebook.py
        - src/dpmpbkit/__init__.py
        - src/dpmpbkit/numerics.py
        - src/dpmpbkit/analysis/__init__.py
        - src/dpmpbkit/analysis/metrics.py
        - src/dpmpbkit/analysis/pb_space.py
        - src/dpmpbkit/analysis/plotting.py
        - src/dpmpbkit/analysis/tables.py
        - src/dpmpbkit/config
        - src/dpmpbkit/control
        - src/dpmpbkit/data.py
        - src/dpmpbkit/io.py
        - src/dpmpbkit/loops
        - src/dpmpbkit/model
        - src/dpmpbkit/names.py
        - src/dpmpbkit/robot
        - src/dpmpbkit/seeding.py
        - src/dpmpbkit/stages/__init__.py
        - src/dpmpbkit/stages/e10_rate_model.py
      params:
        - seed
        - robot
        - shoes.${collect.shoe}
        - collect
        - model
        - train
        - push
        - control_rate.periods_s      # what the model reads of E10's section (rate_setting): not the PD's
        - control_rate.train_epochs   #   filter nor the trials, whose variants reuse these models
      outs:
        - data/models/rate_${key}.pt
        - outputs/notebooks/10_rate_model_${key}.ipynb
      plots:
        - metrics/curves/train_rate_${key}.csv:
            cache: false
            x: epoch
            y: holdout_mse  # and train_mse: the stage's notebook draws both

  control_rate:                       # E10 (ours)
    cmd: ${nb} notebooks/11_control_rate.ipynb outputs/notebooks/11_control_rate.ipynb
    deps:
      - notebooks/11_control_rate.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/plotting_rate.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/model
      - src/dpmpbkit/names.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e10_control_rate.py
      - data/models/proposed.pt
      - data/models/rate_15hz.pt
      - data/models/rate_15hz_candidate1.pt
      - metrics/control_setup.json
    params:
      - seed
      - robot
      - shoes.${collect.shoe}
      - collect
      - train
      - online
      - control
      - push
      - control_rate
    outs:
      - outputs/notebooks/11_control_rate.ipynb
    plots:
      - figures/sim_control_rate.png:
          cache: false
      - figures/sim_control_rate_pd.png:
          cache: false
    metrics:
      - metrics/control_rate.json:
          cache: false

  summary:                            # the study at a glance: headline numbers and this seed's claims
    cmd: ${nb} notebooks/08_summary.ipynb outputs/notebooks/08_summary.ipynb
    deps:
      - notebooks/08_summary.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/claims.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/names.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/summary.py
      - metrics/collect.json
      - metrics/train.json
      - metrics/pb.json
      - metrics/online.json
      - metrics/control.json
      - metrics/shoes.json
      - metrics/generalisation.json
      - metrics/control_rate.json
      - metrics/myoleg_collect.json
      - metrics/myoleg_pb.json
      - metrics/myoleg_online.json
      - metrics/myoleg_control.json
      - metrics/myoleg_generalisation.json
    params:
      - collect.methods
      - push.wrong_pb_states_deg
      - generalisation.designs
    outs:
      - outputs/notebooks/08_summary.ipynb
    metrics:
      - metrics/summary.json:
          cache: false

  report:                             # docs/report.md: the template with every number read from the metric files
    cmd: ${nb} notebooks/12_report.ipynb outputs/notebooks/12_report.ipynb
    deps:
      - notebooks/12_report.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/claims.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/report.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/names.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/report.py
      - docs/report.template.md
      - params.yaml                   # the template may cite any constant
      - metrics/collect.json
      - metrics/train.json
      - metrics/pb.json
      - metrics/online.json
      - metrics/control.json
      - metrics/control_setup.json
      - metrics/shoes.json
      - metrics/generalisation.json
      - metrics/control_rate.json
      - metrics/myoleg_collect.json
      - metrics/myoleg_pb.json
      - metrics/myoleg_online.json
      - metrics/myoleg_body_changes.json
      - metrics/myoleg_control.json
      - metrics/myoleg_generalisation.json
      - metrics/claims.md
      - metrics/seeds
      - metrics/bench.json
      - metrics/pipeline_times.json
      - metrics/trainer_change.json
      - metrics/ablations             # the committed sweeps (python -m dpmpbkit sweep)
      - metrics/retired               # results of runs the pipeline no longer makes, each with its commit
    outs:
      - outputs/notebooks/12_report.ipynb
      - docs/report.md:
          cache: false

  render:                             # ours: clips of E5's first trial, None and DPMPB
    cmd: ${nb} notebooks/09_render.ipynb outputs/notebooks/09_render.ipynb
    deps:
      - notebooks/09_render.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/clips.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/model
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/render_clips.py
      - src/dpmpbkit/study.py
      - data/models/proposed.pt
    params:
      - seed
      - robot
      - shoes.${collect.shoe}
      - collect.shoe
      - control
      - push
      - render
    outs:
      - outputs/notebooks/09_render.ipynb
      - figures/push_none.gif:
          cache: false
      - figures/push_dpmpb.gif:
          cache: false

  # E11: the study on MyoLeg (myo-sim): the same notebooks and stage modules, robot myoleg.
  myoleg_collect:
    foreach: ${myoleg_study.collect.methods}
    do:
      cmd: >-
        ${nb} notebooks/01_collect.ipynb outputs/notebooks/myoleg_01_collect_${item}.ipynb
        -p method ${item} -p robot myoleg -p out_path data/myoleg/collect/${item}.npz
      deps:
        - notebooks/01_collect.ipynb
        - tools/run_notebook.py
        - src/dpmpbkit/__init__.py
        - src/dpmpbkit/numerics.py
        - src/dpmpbkit/analysis/__init__.py
        - src/dpmpbkit/analysis/metrics.py
        - src/dpmpbkit/analysis/pb_space.py
        - src/dpmpbkit/analysis/plotting.py
        - src/dpmpbkit/analysis/tables.py
        - src/dpmpbkit/config
        - src/dpmpbkit/control
        - src/dpmpbkit/data.py
        - src/dpmpbkit/io.py
        - src/dpmpbkit/loops
        - src/dpmpbkit/robot
        - src/dpmpbkit/seeding.py
        - src/dpmpbkit/stages/__init__.py
        - src/dpmpbkit/stages/e1_collect.py
        - src/dpmpbkit/study.py
      params:
        - seed
        - myoleg
        - myoleg_study.collect
      outs:
        - data/myoleg/collect/${item}.npz
        - outputs/notebooks/myoleg_01_collect_${item}.ipynb

  myoleg_train:
    foreach: ${myoleg_study.train_runs}
    do:
      cmd: >-
        ${nb} notebooks/02_train.ipynb outputs/notebooks/myoleg_02_train_${key}.ipynb
        -p run ${key} -p robot myoleg -p data_path data/myoleg/collect/${item}.npz
        -p model_path data/myoleg/models/${key}.pt -p curve_path metrics/curves/myoleg_train_${key}.csv
      deps:
        - notebooks/02_train.ipynb
        - tools/run_notebook.py
        - src/dpmpbkit/__init__.py
        - src/dpmpbkit/numerics.py
        - src/dpmpbkit/analysis/__init__.py
        - src/dpmpbkit/analysis/pb_space.py
        - src/dpmpbkit/analysis/plotting.py
        - src/dpmpbkit/analysis/tables.py
        - src/dpmpbkit/config
        - src/dpmpbkit/data.py
        - src/dpmpbkit/io.py
        - src/dpmpbkit/model
        - src/dpmpbkit/robot
        - src/dpmpbkit/seeding.py
        - src/dpmpbkit/stages/__init__.py
        - src/dpmpbkit/stages/e2_train.py
        - src/dpmpbkit/study.py
        - data/myoleg/collect/${item}.npz
      params:
        - seed
        - model
        - train
        - train_runs
        - myoleg_study.train_epochs
        - myoleg_study.train_runs
      outs:
        - data/myoleg/models/${key}.pt
        - outputs/notebooks/myoleg_02_train_${key}.ipynb
      plots:
        - metrics/curves/myoleg_train_${key}.csv:
            cache: false
            x: epoch
            y: holdout_mse  # and train_mse: the stage's notebook draws both

  myoleg_collect_summary:             # E1 on MyoLeg: the three collection methods side by side
    cmd: >-
      ${nb} notebooks/01_collect_summary.ipynb outputs/notebooks/myoleg_01_collect_summary.ipynb -p robot myoleg
      -p data_dir data/myoleg/collect -p figure_path figures/myoleg_collect.png -p metrics_path metrics/myoleg_collect.json
    deps:
      - notebooks/01_collect_summary.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e1_summary.py
      - src/dpmpbkit/study.py
      - data/myoleg/collect/random.npz
      - data/myoleg/collect/gradual.npz
      - data/myoleg/collect/proposed.npz
    params:
      - myoleg
      - myoleg_study.collect
    outs:
      - outputs/notebooks/myoleg_01_collect_summary.ipynb
    plots:
      - figures/myoleg_collect.png:
          cache: false
    metrics:
      - metrics/myoleg_collect.json:
          cache: false

  myoleg_pb_map:                      # E2/E3 on MyoLeg: held-out errors and the PB map
    cmd: >-
      ${nb} notebooks/03_pb_map.ipynb outputs/notebooks/myoleg_03_pb_map.ipynb -p robot myoleg
      -p model_dir data/myoleg/models -p figure_path figures/myoleg_pb_map.png -p pb_metrics_path metrics/myoleg_pb.json
      -p train_metrics_path metrics/myoleg_train.json
    deps:
      - notebooks/03_pb_map.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/model
      - src/dpmpbkit/robot
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e3_pb_map.py
      - src/dpmpbkit/study.py
      - data/myoleg/models/random.pt
      - data/myoleg/models/gradual.pt
      - data/myoleg/models/proposed.pt
    params:
      - seed
      - myoleg
      - myoleg_study.collect.methods
      - myoleg_study.train_runs
      - train.rollout_steps_eval
    outs:
      - outputs/notebooks/myoleg_03_pb_map.ipynb
    plots:
      - figures/myoleg_pb_map.png:
          cache: false
    metrics:
      - metrics/myoleg_train.json:
          cache: false
      - metrics/myoleg_pb.json:
          cache: false

  myoleg_online:                      # E4 on MyoLeg: online p at untrained states
    cmd: >-
      ${nb} notebooks/04_online.ipynb outputs/notebooks/myoleg_04_online.ipynb -p robot myoleg
      -p model_dir data/myoleg/models -p figure_path figures/myoleg_pb.png -p metrics_path metrics/myoleg_online.json
      -p trajectories_path data/myoleg/online/pb_trajectories.npz
    deps:
      - notebooks/04_online.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/model
      - src/dpmpbkit/names.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e4_online.py
      - src/dpmpbkit/study.py
      - data/myoleg/models/random.pt
      - data/myoleg/models/gradual.pt
      - data/myoleg/models/proposed.pt
    params:
      - seed
      - myoleg
      - myoleg_study.collect
      - myoleg_study.online_test_states_deg
      - online
    outs:
      - outputs/notebooks/myoleg_04_online.ipynb
      - data/myoleg/online/pb_trajectories.npz
    plots:
      - figures/myoleg_pb.png:
          cache: false
    metrics:
      - metrics/myoleg_online.json:
          cache: false

  myoleg_body_changes:                # E11: what each body change does to the push response; the step response
    cmd: ${nb} notebooks/13_body_changes.ipynb outputs/notebooks/13_body_changes.ipynb
    deps:
      - notebooks/13_body_changes.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/plotting_myoleg.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e11_body_changes.py
    params:
      - seed
      - myoleg
      - myoleg_study.collect
      - myoleg_study.push
      - myoleg_study.body_changes
    outs:
      - outputs/notebooks/13_body_changes.ipynb
    plots:
      - figures/myoleg_body_changes.png:
          cache: false
    metrics:
      - metrics/myoleg_body_changes.json:
          cache: false

  myoleg_render:                      # E11: clips of E5's first trial on MyoLeg, None and DPMPB
    cmd: >-
      ${nb} notebooks/09_render.ipynb outputs/notebooks/myoleg_09_render.ipynb -p robot myoleg
      -p model_path data/myoleg/models/proposed.pt -p none_path figures/myoleg_push_none.gif
      -p dpmpb_path figures/myoleg_push_dpmpb.gif
    deps:
      - notebooks/09_render.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/clips.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/model
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/render_clips.py
      - src/dpmpbkit/study.py
      - data/myoleg/models/proposed.pt
    params:
      - seed
      - myoleg
      - myoleg_study.collect.shoe
      - myoleg_study.push
      - control
      - render
    outs:
      - outputs/notebooks/myoleg_09_render.ipynb
      - figures/myoleg_push_none.gif:
          cache: false
      - figures/myoleg_push_dpmpb.gif:
          cache: false

  myoleg_push:
    cmd: >-
      ${nb} notebooks/05_push.ipynb outputs/notebooks/myoleg_05_push.ipynb -p robot myoleg
      -p model_dir data/myoleg/models -p record_dir data/myoleg/push -p metrics_path metrics/myoleg_control.json
      -p derived_path metrics/myoleg_control_setup.json -p figure_e5 figures/myoleg_control1.png
      -p figure_e6 figures/myoleg_control2.png -p figure_e7 figures/myoleg_control3.png
    deps:
      - notebooks/05_push.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/model
      - src/dpmpbkit/names.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e5_push.py
      - src/dpmpbkit/study.py
      - data/myoleg/models/random.pt
      - data/myoleg/models/gradual.pt
      - data/myoleg/models/proposed.pt
    params:
      - seed
      - myoleg
      - online
      - control
      - myoleg_study
    outs:
      - outputs/notebooks/myoleg_05_push.ipynb
      - data/myoleg/push
    plots:
      - figures/myoleg_control1.png:
          cache: false
      - figures/myoleg_control2.png:
          cache: false
      - figures/myoleg_control3.png:
          cache: false
    metrics:
      - metrics/myoleg_control.json:
          cache: false
      - metrics/myoleg_control_setup.json:
          cache: false

  myoleg_collect_drawn:               # ours (E9 on MyoLeg): body states drawn continuously
    cmd: >-
      ${nb} notebooks/01_collect.ipynb outputs/notebooks/myoleg_01_collect_drawn.ipynb
      -p method proposed -p experiment drawn -p robot myoleg -p out_path data/myoleg/collect/drawn.npz
      -p metrics_path metrics/myoleg_collect_drawn.json
    deps:
      - notebooks/01_collect.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e1_collect.py
      - src/dpmpbkit/study.py
    params:
      - seed
      - myoleg
      - myoleg_study.collect
      - myoleg_study.drawn_states
    outs:
      - data/myoleg/collect/drawn.npz
      - outputs/notebooks/myoleg_01_collect_drawn.ipynb
    metrics:
      - metrics/myoleg_collect_drawn.json:
          cache: false

  myoleg_generalisation:              # E9 on MyoLeg (E11)
    cmd: >-
      ${nb} notebooks/07_generalisation.ipynb outputs/notebooks/myoleg_07_generalisation.ipynb -p robot myoleg
      -p model_dir data/myoleg/models -p control_setup_path metrics/myoleg_control_setup.json
      -p metrics_path metrics/myoleg_generalisation.json -p states_path metrics/myoleg_generalisation_states.json
      -p figure_path figures/myoleg_generalisation.png -p nearest_figure_path figures/myoleg_generalisation_nearest.png
      -p bias_figure_path figures/myoleg_generalisation_bias.png
    deps:
      - notebooks/07_generalisation.ipynb
      - tools/run_notebook.py
      - src/dpmpbkit/__init__.py
      - src/dpmpbkit/numerics.py
      - src/dpmpbkit/analysis/__init__.py
      - src/dpmpbkit/analysis/metrics.py
      - src/dpmpbkit/analysis/pb_space.py
      - src/dpmpbkit/analysis/plotting.py
      - src/dpmpbkit/analysis/plotting_generalisation.py
      - src/dpmpbkit/analysis/tables.py
      - src/dpmpbkit/config
      - src/dpmpbkit/control
      - src/dpmpbkit/controllers.py
      - src/dpmpbkit/data.py
      - src/dpmpbkit/io.py
      - src/dpmpbkit/loops
      - src/dpmpbkit/model
      - src/dpmpbkit/parallel.py
      - src/dpmpbkit/robot
      - src/dpmpbkit/seeding.py
      - src/dpmpbkit/stages/__init__.py
      - src/dpmpbkit/stages/e9_generalisation.py
      - src/dpmpbkit/study.py
      - data/myoleg/models/ours.pt
      - data/myoleg/models/ours_member1.pt
      - data/myoleg/models/ours_member2.pt
      - metrics/myoleg_control_setup.json
    params:
      - seed
      - myoleg
      - online
      - control
      - myoleg_study.collect
      - myoleg_study.push
      - myoleg_study.generalisation
    outs:
      - outputs/notebooks/myoleg_07_generalisation.ipynb
      - metrics/myoleg_generalisation_states.json:
          cache: false
    plots:
      - figures/myoleg_generalisation.png:
          cache: false
      - figures/myoleg_generalisation_nearest.png:
          cache: false
      - figures/myoleg_generalisation_bias.png:
          cache: false
    metrics:
      - metrics/myoleg_generalisation.json:
          cache: false
