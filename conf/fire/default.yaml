# Fire risk model (eq. 3-5) and the 7-day Poisson event stream (paper 3.1, 5.2.3).
# Schema: uavfire.fire.config.FireConfig; reasoning in docs/model.md "Fire model".
defaults:
  - fire_schema

name: default
alpha: 1.0                   # eq. 4 weight of building density B (built fraction of ground)
beta: 1.0                    # eq. 4 weight of population density N (normalised to max 1)
density_radius_m: 100.0      # B is the built fraction within a (2r)^2 window
population_weight:           # people per cluster kernel, relative to high-rise housing
  commercial: 0.6
  highrise_residential: 1.0
  single_storey: 0.5
  villa: 0.25
commercial_min_height_m: 80.0  # ladder-truck reach: commercial high-rise fires burn in towers taller than this, on floors above it (section 3.1)
dense_min_b: 0.25            # suitable: residential where B >= 0.25 (the densest ~third of housing)
rate_per_day:                # rescue-relevant fires per day (Poisson), per city type
  small: 2.0
  dual: 4.0
  large: 6.0
default_rate_per_day: 3.0    # for a city type not listed above
standoff_m: 10.0             # D_min: goal voxel stand-off from the facade (eq. 12)
class_shares:                # the two fire classes of section 3.1; each in [0, 1], summing to 1.
  commercial_highrise: 0.5   # The paper names both as the areas calling for UAVs and gives no split;
  dense_residential: 0.5     # eq. 5 weighs their peak floors (100 m, 15 m) alike (f_h = 1): equal shares
residential_max_standoff_m: 30.0  # a blocked residential facade is served from the street or above the roof, this close
