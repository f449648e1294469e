<?xml version="1.0"?>
<opencv_storage>
<image_width>1920</image_width>
<image_height>1080</image_height>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    1402.1234567890119 0. 959.75 0. 1403.5 541.25 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>1</rows>
  <cols>5</cols>
  <dt>d</dt>
  <data>
    0.1123456789 -0.23456789010000001 0.0012340000000000001
    -0.00056700000000000001 0.078899999999999998</data></distortion_coefficients>
<avg_reprojection_error>0.31415926535897931</avg_reprojection_error>
</opencv_storage>
