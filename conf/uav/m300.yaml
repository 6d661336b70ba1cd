# DJI Matrice 300 RTK (paper section 5.2.2). Schema: uavfire.uav.UAVSpec.
defaults:
  - uav_schema

name: m300
cruise_mps: 23.0
ascent_mps: 6.0
descent_mps: 5.0
max_pitch_deg: 30.0
max_yaw_deg: 90.0      # not given by the paper; see docs/model.md
range_m: 15000.0
endurance_s: 3300.0    # 55 min
size_m: [0.81, 0.67, 0.43]
