# Large city: one big commercial core with satellite residential clusters (paper 5.2.1).
# Schema: uavfire.city.config.CityConfig; reasoning for every value in docs/model.md.
defaults:
  - city_schema

name: large
width_m: 6000.0          # 6 km x 6 km
depth_m: 6000.0
height_m: 350.0          # grid top; 1200 x 1200 x 70 = 100.8 M voxels at 5 m
cell_m: 5.0
block_m: 100.0
street_m: 20.0
lot_m: 50.0
commercial_mu: 4.5
commercial_sigma: 0.6
h_max_m: 320.0           # a metropolitan skyline (supertall towers are out of the band anyway)
band_min_m: 10.0
band_max_m: 330.0
clusters:
  - {type: commercial, x_m: 3000.0, y_m: 3000.0, radius_m: 450.0, lots: 450}
  # high-rise ring around (and overlapping) the core
  - {type: highrise_residential, x_m: 3000.0, y_m: 3000.0, radius_m: 900.0, lots: 600}
  # satellite residential clusters
  - {type: highrise_residential, x_m: 1200.0, y_m: 4800.0, radius_m: 350.0, lots: 220}
  - {type: single_storey, x_m: 4800.0, y_m: 4800.0, radius_m: 400.0, lots: 260}
  - {type: single_storey, x_m: 1200.0, y_m: 1200.0, radius_m: 400.0, lots: 260}
  - {type: villa, x_m: 4800.0, y_m: 1200.0, radius_m: 350.0, lots: 160}
  - {type: highrise_residential, x_m: 3000.0, y_m: 700.0, radius_m: 300.0, lots: 150}
no_fly: []
base_xy_m: null          # null: the free ground column nearest the point `base` names
base: centre             # origin: the paper's take-off point, grid point (0, 0) | centre (docs/model.md)
base_clearance_m: 15.0   # the pad column keeps this far from every building (eq. 12 on take-off)
# geo-reference of grid point (0, 0, 0), the south-west ground corner (docs/export.md):
# ArduPilot SITL's default home, so exported missions load in a stock simulator
origin_lat_deg: -35.363261
origin_lon_deg: 149.16523
origin_alt_m: 584.0      # ground altitude AMSL
