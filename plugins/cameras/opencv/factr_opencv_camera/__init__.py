"""factr camera plugins: OpenCV (UVC webcams, ZED 2 as a UVC stereo camera, video files), synthetic."""
