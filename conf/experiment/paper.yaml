# @package _global_
# The paper's setup (section 5.2): three city types x four planners x 20
# repetitions of a 7-day fire period, one job per (city, planner, seed).
#   python -m uavfire.bench --multirun experiment=paper hydra/launcher=joblib
out: results/paper        # its own directory (docs/report.md): never mixed with another experiment's runs
days: 7.0
reps: 1
hydra:
  sweeper:
    params:
      city: small,dual,large
      planner: astar,improved_astar,weighted_astar,rrt_star,apf
      seed: range(0,20)
