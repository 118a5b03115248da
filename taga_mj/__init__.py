"""taga-mj: Taga's (1995) neuro-musculo-skeletal model of human walking, on MuJoCo.

The package is built like the paper's Fig. 5: the musculo-skeletal system and the
neural system (the model, ``model/``), their interaction simulated (``sim/``), and the
layers that read, vary and show the runs. Imports run down the layers only (a module
imports from its own layer or lower ones; ``tests/test_layout.py`` checks it)::

    taga_mj/
      errors.py  files.py  jit.py      0 base: ConfigError, atomic files, the kernel compiler,
      mjlib.py  layout.py                libmujoco and its profiling-timer switch, named layouts
      config/                          1 the parameters of lists J and K, configurations
        params.py  load.py  packing.py
        configs/*.toml  experiments/*.toml
      model/                           2 the model, equations only (Fig. 5)
        functions.py                     f and 1
        body/                            the musculo-skeletal system (eq. 10-19)
          segments.py  coords.py  ground.py  passive.py  dynamics.py  mjcf.py
          in_step.py                     eq. 11 and eq. 12 as MuJoCo callbacks (mj_step)
        neural/                          the neural system (eq. 3-9, 20-30)
          sensory.py  rhythm.py  motor.py  controller.py
        frame.py                         what the neural system sees of the body
        torques.py                       prescribed joint torques (no neural system)
      sim/                             3 the interaction, simulated: the one closed loop
        state.py  switching.py  crossing.py  loop.py  adaptive.py  schedule.py
        simulate.py
        engines/                         common.py  reference.py  mujoco.py  factory.py
      analysis/                        4 one run read: gait, clinical curves, people, claims
        gait.py  run.py  clinical.py  cycles.py  resim.py  gait_analysis.py  comparison.py
        human.py  claims.py  crossval.py  checks.py  export.py
        floquet/                         the walk's limit cycle and its multipliers
          section.py  crossing.py  returnmap.py  newton.py  decay.py  stability.py
      studies/                         5 many runs: experiments, sweeps, searches
        experiment.py  sweep.py  pool.py  progress.py  common.py  robustness.py  pushmap.py
        curves.py  convergence.py  readings.py  transcriptions.py  scorecard.py  standing.py
        initiation.py  stopping.py  protocols.py  contacts.py
        tune/                            the CMA-ES search
          space.py  objectives.py  task.py  checkpoint.py  search.py  outputs.py
          summary.py  protocol.py  robust.py  command.py  __main__.py
      media/                           6 figures, reports, videos, the live viewer
        figures.py  report.py  viewer.py
        render/                          videos of a run
          gl.py  sampler.py  scene.py  overlay.py  encoder.py  __main__.py
      cli.py  bench.py  entry.py       7 the command line, its benchmark, the console script
      bench_parts.py                     where a step's time goes (the benchmark's parts)
      data/                              human gait data, the scorecard's walkers

Each subpackage's docstring says what it holds and what it may import.
"""

__version__ = "0.1.0"
