# Dual-core city: two commercial cores joined by a mixed high-rise corridor (paper 5.2.1).
# Schema: uavfire.city.config.CityConfig; reasoning for every value in docs/model.md.
defaults:
  - city_schema

name: dual
width_m: 4000.0          # 4 km x 2.8 km: two cores 1.6 km apart
depth_m: 2800.0
height_m: 300.0          # grid top; 800 x 560 x 60 = 26.9 M voxels at 5 m
cell_m: 5.0
block_m: 100.0
street_m: 20.0
lot_m: 50.0
commercial_mu: 4.5
commercial_sigma: 0.6
h_max_m: 250.0
band_min_m: 10.0
band_max_m: 290.0
clusters:
  - {type: commercial, x_m: 1200.0, y_m: 1400.0, radius_m: 280.0, lots: 150}
  - {type: commercial, x_m: 2800.0, y_m: 1400.0, radius_m: 280.0, lots: 150}
  # between the cores and overlapping both: the taller mixed-use corridor
  - {type: highrise_residential, x_m: 2000.0, y_m: 1400.0, radius_m: 350.0, lots: 150}
  - {type: single_storey, x_m: 2000.0, y_m: 450.0, radius_m: 400.0, lots: 180}
  - {type: villa, x_m: 2000.0, y_m: 2350.0, radius_m: 300.0, lots: 100}
  - {type: highrise_residential, x_m: 500.0, y_m: 2300.0, radius_m: 250.0, lots: 70}
no_fly: []
base_xy_m: null          # null: the free ground column nearest the point `base` names
base: centre             # origin: the paper's take-off point, grid point (0, 0) | centre (docs/model.md)
base_clearance_m: 15.0   # the pad column keeps this far from every building (eq. 12 on take-off)
# geo-reference of grid point (0, 0, 0), the south-west ground corner (docs/export.md):
# ArduPilot SITL's default home, so exported missions load in a stock simulator
origin_lat_deg: -35.363261
origin_lon_deg: 149.16523
origin_alt_m: 584.0      # ground altitude AMSL
