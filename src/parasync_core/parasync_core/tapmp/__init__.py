"""The three-axis parallel motion platform (TAPMP) of Zhou, Gao & Zhang, Actuators 2024, 13, 166."""
