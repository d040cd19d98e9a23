//! The linear inverted pendulum at constant height z0 (paper eq. 15, 23, 27-30).

/// Orbit energy of eq. 28 about a pivot at `pivot`, J/kg:
/// E = xdot^2 / 2 - g / (2 z0) (x - pivot)^2.
pub fn orbit_energy(xdot: f64, x_minus_pivot: f64, g: f64, z0: f64) -> f64 {
    0.5 * xdot * xdot - g / (2.0 * z0) * x_minus_pivot * x_minus_pivot
}

/// Natural frequency sqrt(g / z0), 1/s.
pub fn omega(g: f64, z0: f64) -> f64 {
    (g / z0).sqrt()
}

/// Exact solution of x'' = w^2 (x - p) over `dt` with the ZMP `p` held: (x, xdot) after it.
/// The orbit energy about `p` is conserved to rounding.
pub fn step(x: f64, v: f64, p: f64, w: f64, dt: f64) -> (f64, f64) {
    let (s, c) = ((w * dt).sinh(), (w * dt).cosh());
    let y = x - p;
    (p + y * c + v / w * s, y * w * s + v * c)
}
