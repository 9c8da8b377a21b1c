"""hetform simulator: the world the agents live in.

``plant`` integrates one vehicle's physical plant (Appendix) with RK4 under zero-order-hold
inputs and time-varying disturbances; ``world`` owns every plant, synthesises the agents'
measurements and radio deliveries (with link faults), guards the commands, and computes the
ground truth with the formation error of Eq. (5); ``node`` is the thin rclpy shell around it.
"""
