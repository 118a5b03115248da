"""Tuning at scale: CMA-ES over the model's parameters (``taga-mj tune OBJECTIVE --out DIR``).

The paper (section 4.6) tuned the rhythmic force coefficients (d) and the sensory
input strengths (e) "through a trial-and-error process", with the initial conditions
(list K) and (a), (b), (c), (f) fixed. This module makes that procedure, and a fit of
the gait to the human data shipped in the package, a search.

Search space
    The coordinates x_k of the searched values v_k against the published ones: the
    log-factors x_k = log(v_k / v_k^paper), or, for the extensions (ext. 1-4, not in
    Taga 1995; their published value is 0 or a set angle), linear steps x_k = 2 log 3
    (v_k - v_k^paper) / (high - low) over the stated search range [low, high] of
    :data:`~taga_mj.studies.tune.space.RANGES`, bounded to it (the published values:
    :func:`taga_mj.config.params.paper_config`); every other value is the published one. ``--groups`` names what is searched, comma-separated: the paper's
    lists ``b`` (list J(b), the oscillator: tau, tau', w_flex_ext, beta, u0), ``c``
    (connections), ``d`` (rhythmic p1..p18), ``e`` (sensory q1..q8), ``f`` (impedance
    pi1..pi7); a configuration group (``body``, ``passive``, ...: its real-valued fields
    whose published value is not 0, or that have a search range; a log-factor cannot move
    a 0); or single values ``group.name``. Each log-factor is bounded to [-log 3, log 3] (factors 1/3 .. 3, cma's
    BoundTransform). A candidate outside a field's allowed range (a foot angle beyond
    pi) is an evaluation error, ranked below every walk (below).

Walking (the constraint of both objectives)
    A candidate *walks* when its walk of ``--duration`` s from list K (MuJoCo native,
    RK4 or ``--integrator implicitfast``, the paper's contact) does not fall, is not stalled, has a converged cycle
    (cycle-period CV of the last 10 steady strides below :data:`CONVERGED_CV`, 0.5 %),
    strikes heel first and visits the global states of Fig. 3 in order in every steady
    cycle (:func:`taga_mj.analysis.gait.run_metrics`). A candidate that does not walk scores
    :data:`FAIL` (1000) plus a grade, so that every walking candidate ranks above
    (lower than) every other one (CMA-ES uses only the ranks):

    * it survived the whole walk but misses criteria: ``FAIL + misses / 5`` (0.2 .. 0.8);
    * it fell (or diverged) at t: ``FAIL + 1 + (1 - t / duration)``, so a longer
      survival ranks better (the signal that leads a search from the published values,
      which fall at 1.23 s, to walkers);
    * the evaluation failed (a value out of range, an exception): ``FAIL + 3``.

Objectives (lower is better; for walking candidates)
    ``paper``: the paper's procedure, the configuration nearest the published values
    that walks: the distance ``sum_k x_k^2`` (sum of squared log-ratios; the default
    configuration's one change, q6 x 0.9, is at 0.0111).

    ``human``: the gait as close as the model allows to the human data
    (:mod:`taga_mj.analysis.human`), the weighted sum of (weights :data:`HUMAN_WEIGHTS`):

    * ``hip``, ``knee``, ``ankle`` (weight 1 each): the RMS over 0..100 % of the cycle of
      (model - human mean) / human SD, the right side's mean steady cycle against the
      9-subject group's mean and SD at each percent; 1 means one SD off on average;
    * ``grf_vertical`` (weight 1): the RMS difference of the right foot's vertical GRF
      over the whole cycle [BW], divided by :data:`GRF_SCALE_BW` (0.1 BW; WBDS01 is one
      subject, so the data give no spread and this scale stands in for one);
    * ``grf_first_peak`` (weight 1): how far the vertical GRF's first (loading) peak
      lies outside people's band :data:`FIRST_PEAK_BAND_BW` (1.0-1.25 BW), and
      ``grf_collision`` (weight 1): how far the collision spike after heel strike rises
      above that peak, each in units of GRF_SCALE_BW (:mod:`taga_mj.analysis.cycles`'s
      ``first_peak`` and ``collision_vertical``);
    * ``stance_fraction``, ``double_support_fraction``, ``speed_mps``,
      ``cadence_steps_per_min`` (weight 1/4 each): |model - human value| divided by
      the half-width of the normative range (:func:`taga_mj.analysis.human.normative`; 1 = at
      the range's edge).

    With ``--robust`` (:mod:`taga_mj.studies.tune.robust`) a walker is also pushed
    forward (10 N s at four phases of its cycle) and started from four perturbed list-K
    states, and ``push_failed`` and ``spread_failed`` (the fractions not survived, not
    reaching its cycle; weight 4 each, :data:`~taga_mj.studies.tune.objectives.ROBUST_WEIGHTS`)
    join the sum: a fit to people cannot buy its angles with a fragile gait.

    The walking candidates' objective is capped just below FAIL. The search reads the
    walk's own 5 ms record (:func:`taga_mj.analysis.gait_analysis.analyse` with ``fine=False``); the
    best candidate is walked again at the end and analysed with the 0.25 ms GRF cycles
    (``OUT/best.json``).

Protocol objectives
    ``initiation`` and ``stop``: not the model's parameters but the numbers of a protocol
    of descending commands, scored over seeded spreads: from quiet standing to the
    default's cycle (:mod:`taga_mj.studies.initiation`), from the cycle back to quiet
    standing (:mod:`taga_mj.studies.stopping`); :mod:`taga_mj.studies.tune.protocol` (its
    space, tasks, objective and options ``--setting``, ``--spreads``, ``--spread-seed``,
    ``--time-spread``, ``--resample``; the initiation's ``--cog-spread``,
    ``--lean-from``, ``--rest``, ``--wide``; the stop's ``--phase-spread``,
    ``--tiebreak``, ``--feet``). The search, its checkpoint, resume, execution and files
    are the same (one driver, :func:`~taga_mj.studies.tune.search.search`); ``best.toml``
    is an experiment file. ``--check PROTOCOL`` runs a protocol over spreads on ``--settings``
    (``OUT/check.json``) and ``--toml PROTOCOL`` writes it as an experiment file,
    instead of a search.

Search
    CMA-ES (the ``cma`` package) from the mean ``--start`` (default: the published
    values, x = 0) with step ``--sigma0`` (in log units: 0.1 is about 10 %) and
    population ``--popsize`` (default cma's 4 + 3 ln n); whole generations while the
    budget ``--evaluations`` allows, or until cma's own stopping rules end it. Its
    random numbers come from a ``numpy.random.Generator`` seeded with ``--seed`` (cma's
    ``randn`` option), never from numpy's global state, and travel with the pickled
    search state: the same seed gives the same search, resumed or not.

Run to its answer (``--converge``, ``--restarts N``, ``--restart-regime``)
    With ``--converge`` a run of CMA-ES also ends when it has stalled: its best
    objective so far fell by at most 1 % of it over the last 10 generations
    (:func:`~taga_mj.studies.tune.search.stalled`; only once it walks). Up to
    ``--restarts`` restarts follow where a run ends (:func:`~taga_mj.studies.tune.search.next_restart`):
    ``ipop`` doubles the population each time (Auger & Hansen 2005); ``bipop`` (Hansen
    2009) alternates those large runs with small ones (a smaller population and step, at
    most half the last large run's evaluations) while the small ones have spent less.
    Each restart starts from ``--start``'s mean (as cma's ``fmin`` does), or with
    ``--restart-from best`` from the best so far, seeded by (``--seed``, restart number).
    With ``--converge`` the search ends, converged, when a restart (bipop: a large one)
    ends without lowering the best so far by 1 %; else when its restarts or its budget
    are spent. ``tune.json`` lists each run (``restarts``: regime, popsize, sigma0,
    evaluations, why it ended) and every evaluation's ``restart`` is in the history.

Evaluation
    The candidates of a generation are points of :mod:`taga_mj.studies.sweep` (id
    ``eval-00042``, the evaluation's index; params the absolute values) run by its
    machinery: in this process (``--jobs 1``), a spawned process pool (``--jobs N``,
    default one per core) or a Dask cluster (``--dask ADDR``); each run record is
    written atomically to ``OUT/runs/<id>.json`` as it finishes (:func:`evaluate`).

Output folder ``OUT``
    * ``checkpoint.pkl``: after every generation, atomically: the settings, the
      generation, the CMA-ES state (pickled) and every evaluation so far;
    * ``history.csv`` / ``history.json``: every evaluation: generation, index, id,
      objective, walks, status, the criteria missed, distance, gait metrics, the human
      terms, and the searched values (``history.json`` also the coordinates x);
    * ``best.toml``: the best configuration (``base = "paper"`` and the searched
      values), for ``--config OUT/best.toml``;
    * ``convergence.png``: the best and median objective per generation and the best so
      far;
    * ``tune.json``: settings, budget, evaluations, wall time (over every session of a
      resumed search), the best, why it stopped;
    * ``best/`` and ``best.json`` (when the best walks): its walk again, written as
      ``taga-mj walk`` writes a run (so ``taga-mj report --run OUT/best`` works), and its
      objective terms and human comparison from the fine analysis.

Resume
    ``--resume`` continues from ``checkpoint.pkl`` (a larger ``--evaluations`` extends a
    finished search); the run files of the generation that was interrupted are reused,
    so no finished walk is run again. Any other setting that differs is refused,
    naming it. Without ``--resume`` a folder holding a search is refused. Ctrl-C (or
    SIGTERM: ``kill``, a batch system's end of a job) stops the workers, keeps the
    checkpoint of the last whole generation and the finished runs, writes history, best
    and plot, and exits with status 130. (A job started in the background by a
    non-interactive shell ignores SIGINT; stop it with SIGTERM.)

::

    python -m taga_mj.studies.tune paper --out renders/tune-paper --evaluations 600
    python -m taga_mj.studies.tune human --out renders/tune-human --start default --sigma0 0.15
    taga-mj tune stop --out renders/tune-stop --evaluations 160 --spreads 4 --sigma0 0.25
    taga-mj tune stop --check renders/tune-stop/tune.json --spreads 20 --spread-seed 99 \
        --out renders/stop-check

Modules (each one purpose; this package holds their public names)::

    tune/
      space.py        the search space: --groups, the published values, coordinates
      objectives.py   walking, the penalty, the paper and human objectives
      robust.py       the human objective's robustness terms (--robust)
      task.py         one evaluation (TuneTask) and a generation's on the sweep's machinery
      checkpoint.py   the checkpoint: written each generation, read back by --resume
      search.py       the one CMA-ES driver (Problem, search, its restarts) and the objectives' problems (tune)
      outputs.py      history.csv/.json, best.toml, convergence.png
      summary.py      a configuration's gait against the human data (best.json)
      protocol.py     the protocol objectives: their tasks, check and experiment file
      command.py      the command line (main); __main__.py: python -m taga_mj.studies.tune
"""

from .checkpoint import (CHECKPOINT, CHECKPOINT_VERSION, load_checkpoint, save_checkpoint,
                         setting_differences)
from .command import main
from .objectives import (ANGLE_TERMS, CONVERGED_CV, CRITERIA, ERROR_OBJECTIVE, FAIL,
                         FIRST_PEAK_BAND_BW, GRF_SCALE_BW, HUMAN_WEIGHTS, OBJECTIVES,
                         ROBUST_WEIGHTS, SCALAR_TERMS,
                         distance,
                         human_objective, human_terms, misses, objective_of, paper_objective,
                         penalty)
from .outputs import generation_stats, write_best, write_history, write_plot
from .search import (DEFAULT_EVALUATIONS, DEFAULT_SIGMA0, EXIT_INTERRUPTED, REGIMES,
                     STALL_GENERATIONS, STALL_IMPROVEMENT, Problem, Randn, best_of, command_of,
                     entry, next_restart, search, settings_of, stalled, tune)
from .space import (BOUND, DEFAULT_GROUPS, PAPER_LISTS, SearchSpace, changed_values,
                    coordinates, published)
from .summary import config_summary
from .task import DEFAULT_DURATION, KEPT, TuneTask, evaluate, finite
from .protocol import (PROTOCOL_OBJECTIVES, PROTOCOL_TASKS, InitiationTask, SpreadTask,
                       StopTask, box_of)
