# DJI Phantom 3 (FC300S) as calibrated by the OpenDroneMap reconstruction of this flight
# (cameras.json: focal 0.5616905969 of the larger side, k1 0.006, k2 0.016), for the original
# 4000 x 2250 photos; glvl scales it to the 800 x 450 demo frames.
width: 4000
height: 2250
fx: 2246.762
fy: 2246.762
cx: 1999.5
cy: 1124.5
k1: 0.006
k2: 0.016
