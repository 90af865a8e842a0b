"""factr plugin: MuJoCo follower arms (Panda, iiwa14), cameras and contact-rich tasks."""
