% The consistent Case 1 closed loop (SRISE or RISE) written plainly in GNU Octave: a peer for
% hyservo's speed, not part of it. Same model and discretisation as hyservo (linear plant,
% explicit Euler in tanh coordinates at T_s, zero-order hold, actuator limit, classical RK4 with
% n substeps per period), as a plain loop, the way an m-file S-function user would write it.
%
%   octave --no-gui --eval "srise_case1('results/consistent-case1/summary.json', 'srise')"
%
% Parameters and gains are read from the summary.json `hyservo run` wrote; the max |z1| it
% reports is compared with this script's.
function srise_case1(path, controller)
  if nargin < 2, controller = 'srise'; end
  s = jsondecode(fileread(path));
  p = s.parameters.true;
  th = s.parameters.theta_nominal;
  t1 = th.theta1_V_s3_per_m; t2 = th.theta2_V_s_per_m; t3 = th.theta3_V_s2_per_m;
  c = s.controllers.(controller);
  g = c.gains;
  T = s.simulation.period_s; horizon = s.simulation.horizon_s; usat = s.simulation.u_sat_V;
  n = c.substeps; h = T / n;
  m = p.mass_kg; B = p.viscous_friction_N_s_per_m; A = p.area_m2;
  pg = 4 * p.bulk_modulus_Pa / p.total_volume_m3; kg = p.flow_gain_m3_per_s_V;
  kt = p.leakage_m5_per_N_s;
  w = pi;
  x = [0; 0; 0];            % y, v, P_L
  q = 0; ww = 0; integral = 0; z3_0 = NaN;
  N = round(horizon / T);
  max_e = 0;
  force = @(t) (t >= 10 && t <= 12) * 1000 * sin(w * (t - 10));
  deriv = @(x, u, f) [x(2); (x(3) * A - B * x(2) - f) / m; pg * (kg * u - A * x(2) - kt * x(3))];
  tic;
  for k = 0:N
    t = k * T;
    a = 0.020; cc = 0.01;
    s0 = sin(w * t); c0 = cos(w * t);
    s1 = w * c0; s2 = -w^2 * s0; s3 = -w^3 * c0;
    e = exp(-cc * t^2);
    g0 = 1 - e; g1 = 2 * cc * t * e; g2 = (2 * cc - 4 * cc^2 * t^2) * e;
    g3 = (-12 * cc^2 * t + 8 * cc^3 * t^3) * e;
    xd = a * s0 * g0; vd = a * (s1 * g0 + s0 * g1); ad = a * (s2 * g0 + 2 * s1 * g1 + s0 * g2);
    jd = a * (s3 * g0 + 3 * s2 * g1 + 3 * s1 * g2 + s0 * g3);
    f = force(t);
    x3 = (x(3) * A - B * x(2) - f) / m;
    z1 = x(1) - xd; dz1 = x(2) - vd; ddz1 = x3 - ad;
    z2 = dz1 + g.k1 * z1; dz2 = ddz1 + g.k1 * dz1;
    ua = t1 * jd + t2 * vd + t3 * ad;
    if strcmp(controller, 'srise')
      z3 = dz2 + g.k2 * z2 + q;
      u = ua + g.gamma1 * ww;
      q = q + T * (-g.gamma1 * g.kr1 * z3 - g.kr2 * q);
      ww = ww + T * (-g.kr1 * g.k3 * z3 - g.beta * sign(z3));
      q = max(-1, min(1, q)); ww = max(-1, min(1, ww));
    else
      z3 = dz2 + g.k2 * z2;
      if isnan(z3_0), z3_0 = z3; end
      u = ua - g.kr1 * (z3 - z3_0) - integral;
      integral = integral + T * (g.kr1 * g.k3 * z3 + g.beta * sign(z3));
    end
    max_e = max(max_e, abs(z1));
    if k == N, break; end
    u = max(-usat, min(usat, u));
    for st = 0:n-1
      ts = t + st * h;
      f0 = force(ts); fm = force(ts + h / 2); f1 = force(ts + h);
      k1 = deriv(x, u, f0);
      k2 = deriv(x + h / 2 * k1, u, fm);
      k3 = deriv(x + h / 2 * k2, u, fm);
      k4 = deriv(x + h * k3, u, f1);
      x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    end
  end
  wall = toc;
  ours = c.max_abs_error_m;
  printf('octave %s: max|z1| = %.9e m (hyservo %.9e, relative difference %.2e); %.3f s wall\n', ...
         controller, max_e, ours, abs(max_e - ours) / ours, wall);
end
