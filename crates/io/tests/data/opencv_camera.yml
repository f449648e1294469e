%YAML 1.2
---
image_width: 1920
image_height: 1080
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1402.1234567890119, 0., 959.75, 0., 1403.5, 541.25, 0., 0.,
       1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0.1123456789, -0.23456789010000001, 0.0012340000000000001,
       -0.00056700000000000001, 0.078899999999999998 ]
avg_reprojection_error: 0.31415926535897931
