# @package _global_
# The paper's setup (section 5.2): three city types x four planners x 20
# repetitions of a 7-day fire period, one job per (city, planner, seed).
#   python -m uavfire.bench --multirun experiment=paper hydra/launcher=joblib
out: results/paper        # its own directory (docs/report.md): never mixed with another experiment's runs
days: 7.0
reps: 1
city:
  # The paper takes off from the grid origin (section 3.2.1): `city.base=origin`. Measured, that
  # multiplies exact A*'s expansions per mission by 5-20 (a 4-6x longer approach), far
  # beyond this sweep's 15-min budget, so the sweep keeps the centre until the planners can afford
  # it (docs/model.md "city.base"); `experiment=paper_origin` is this sweep from the origin.
  base: centre
hydra:
  sweeper:
    # the first key varies slowest: the planners of one (seed, city) run one after another,
    # so a worker reuses the city it just built (uavfire.experiment._LastScenario), and
    # small, dual and large jobs interleave (no all-large tail on one core); large first,
    # so the sweep ends on short small-city jobs and neither core waits long for the other
    params:
      seed: range(0,20)
      city: large,dual,small
      planner: astar,improved_astar,weighted_astar,rrt_star,apf
