//! Human-readable summary of a [`RobotModel`] (`gaitlab model`).

use std::fmt::Write;

use model::{JOINT_NAMES, RobotModel, Side};

/// Links with masses, joints with axes and limits, total mass, leg reach and sole size.
pub fn model_summary(m: &RobotModel) -> String {
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = write_summary(&mut s, m);
    s
}

fn write_summary(s: &mut String, m: &RobotModel) -> std::fmt::Result {
    writeln!(s, "robot {} ({})", m.name, m.source_name)?;
    writeln!(
        s,
        "links: {}, total mass {:.3} kg",
        m.links.len(),
        m.total_mass()
    )?;
    writeln!(
        s,
        "  {:<20} {:>8} {:>24} {:>30}",
        "link", "mass kg", "com m (link frame)", "inertia diag kg m^2"
    )?;
    for l in &m.links {
        writeln!(
            s,
            "  {:<20} {:>8.3} {:>7.3} {:>7.3} {:>7.3}   {:>9.5} {:>9.5} {:>9.5}",
            l.name,
            l.mass,
            l.com.x,
            l.com.y,
            l.com.z,
            l.inertia[(0, 0)],
            l.inertia[(1, 1)],
            l.inertia[(2, 2)]
        )?;
    }
    writeln!(s, "joints: {} actuated", JOINT_NAMES.len())?;
    writeln!(
        s,
        "  {:<16} {:>14} {:>18} {:>10} {:>10}",
        "joint", "axis", "limits rad", "effort N m", "vel rad/s"
    )?;
    for i in 0..JOINT_NAMES.len() {
        let j = m.actuated_joint(i);
        writeln!(
            s,
            "  {:<16} ({:>4.1} {:>4.1} {:>4.1}) [{:>6.3}, {:>6.3}] {:>10.1} {:>10.1}",
            j.name, j.axis.x, j.axis.y, j.axis.z, j.lower, j.upper, j.effort, j.velocity
        )?;
    }
    for side in Side::BOTH {
        let leg = &m.legs[side.index()];
        let sole = &m.soles[side.index()];
        let foot = &m.links[m.feet[side.index()]];
        writeln!(
            s,
            "{side} leg: hip at ({:.3}, {:.3}, {:.3}) m in the trunk frame, thigh {:.3} m, shin {:.3} m, reach {:.3} m",
            leg.hip_offset.x,
            leg.hip_offset.y,
            leg.hip_offset.z,
            leg.thigh,
            leg.shin,
            leg.reach()
        )?;
        writeln!(
            s,
            "{side} sole: {:.3} m x {:.3} m (l_ab {:.3}, l_af {:.3}), ankle height l_an {:.3} m, {} contact spheres of radius {:.3} m",
            sole.l_ab + sole.l_af,
            2.0 * sole.half_width,
            sole.l_ab,
            sole.l_af,
            sole.l_an,
            foot.contacts.len(),
            foot.contacts.first().map_or(0.0, |c| c.radius)
        )?;
    }
    writeln!(
        s,
        "trunk mass centre {:.3} m above the hip-joint line (the paper's hip height H_h is measured there)",
        m.trunk_com_height()
    )
}
