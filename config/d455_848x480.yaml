# The D455 at 848x480, Intel's recommended depth resolution (the paper flies 424x240): the
# field of view of the 424x240 camera (90 x 59 deg) with twice the focal length, so a structure
# is twice as many pixels wide and the depth error at a range is half (z^2 subpixel / (f B)).
# For `--config`:
#   arcnav fly --config config/d455_848x480.yaml --sensing realistic ...
#   arcnav campaign campaigns/branches_realistic_848.yaml --config config/d455_848x480.yaml ...
# A flight costs about five times as much per simulated second (docs/results.md, "Branches of
# 1-5 cm with the D455 at 848x480"; the vehicle's settings for it are in docs/ros.md).
camera:
  intrinsics: {width_px: 848, height_px: 480, fx_px: 425, fy_px: 425, cx_px: 424, cy_px: 240}
