"""factr follower plugin for Franka Panda / FR3 arms over FCI (pylibfranka)."""
