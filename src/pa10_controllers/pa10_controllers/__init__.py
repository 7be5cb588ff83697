"""Every joint controller of Wronka (2010) and a ROS 2 node that runs and switches them."""
