"""hetform_agent: the on-board formation controller of the paper's Secs. 2-5.

A pure numpy core (no ROS imports) and one thin rclpy node per vehicle (``node.py``).

Glossary (symbol in the paper -> name in the code):

=====================  ==========================  ==========================================
paper                  code                        where
=====================  ==========================  ==========================================
q_i = [x, y, theta]    ``q``, ``theta``            model (1)
v_x, v_y, omega        ``v_x``, ``v_y``, ``omega``  model (1), body frame
f_x, f_y, f_omega      ``generic_terms``            model (1), ``vehicles/``
a_y, a_omega           ``a_y``, ``a_omega``         model (1)
tau_1, tau_2           ``tau1``, ``tau2``           model (1), Eqs. (12)-(13)
eta_i                  ``eta``                      Assumption 1, Eq. (3)
w_ij, d_ij(t)          ``weight``, ``Offset``       Eqs. (5)-(6), ``offsets.py``
rel_j, v_j             ``RelativePose``/``Motion``  Eq. (6) inputs, ``motion.py``
xbar, ybar             ``pbar`` (and derivatives)   Eq. (6), ``neighbors.py``
thetabar, omegabar     ``thetabar``, ``omegabar``   ODE (7), ``feasible_heading.py``
vbar_x, vbar_y         ``vbar_x``, ``vbar_y``       ODE (7)
z_i = [z1, z2, z3]     ``z``                        Eq. (8), ``error_transform.py``
J(theta)               rotation by ``theta``        Eq. (9)
Lambda = diag(lambda)  ``lambda_``                  Eq. (8)
Psi_i                  ``psi``                      Eq. (15)
u_1, u_2               ``u1``, ``u2``               Eqs. (21), (25), Remark 3, ``laws.py``
s_i, c_i               ``s``, ``c``                 Eq. (22)
k_1, k_2               ``k1``, ``k2``               Eqs. (21), (25), (27)
sign ~ tanh(./phi)     ``sat``, ``phi``             Sec. 6 (boundary layer)
=====================  ==========================  ==========================================
"""

__version__ = "0.1.0"
