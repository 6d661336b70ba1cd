# Small city: one commercial centre ringed by residential clusters (paper 5.2.1).
# Schema: uavfire.city.config.CityConfig; reasoning for every value in docs/model.md.
defaults:
  - city_schema

name: small
width_m: 2400.0          # 2.4 km x 2.4 km: a county-level town centre
depth_m: 2400.0
height_m: 250.0          # grid top; 480 x 480 x 50 = 11.5 M voxels at 5 m
cell_m: 5.0              # the paper's grid (section 5.2.1)
block_m: 100.0           # square blocks ...
street_m: 20.0           # ... separated by 20 m streets (free corridors)
lot_m: 50.0              # 2 x 2 lots per block; a house lot holds 2 x 2 houses
commercial_mu: 4.5       # eq. 1 with mu and sigma in their intended places (median 90 m)
commercial_sigma: 0.6
h_max_m: 200.0           # commercial truncation (eq. 1 support); tallest tower in a small city
band_min_m: 10.0         # eq. 11: H_min (above roofs of low houses, street-canyon flight allowed)
band_max_m: 240.0        # eq. 11: H_max
clusters:                # radius_m = sigma of the Gaussian density falloff
  - {type: commercial, x_m: 1200.0, y_m: 1200.0, radius_m: 250.0, lots: 120}
  - {type: highrise_residential, x_m: 800.0, y_m: 1550.0, radius_m: 250.0, lots: 110}
  - {type: single_storey, x_m: 1700.0, y_m: 800.0, radius_m: 330.0, lots: 150}
  - {type: villa, x_m: 600.0, y_m: 650.0, radius_m: 250.0, lots: 80}
no_fly: []               # e.g. [{x0_m: 0, x1_m: 100, y0_m: 0, y1_m: 100, z0_m: 0, z1_m: 250}]
base_xy_m: null          # null: the free ground column nearest the point `base` names
base: centre             # origin: the paper's take-off point, grid point (0, 0) | centre (docs/model.md)
base_clearance_m: 15.0   # the pad column keeps this far from every building (eq. 12 on take-off)
# geo-reference of grid point (0, 0, 0), the south-west ground corner (docs/export.md):
# ArduPilot SITL's default home, so exported missions load in a stock simulator
origin_lat_deg: -35.363261
origin_lon_deg: 149.16523
origin_alt_m: 584.0      # ground altitude AMSL
