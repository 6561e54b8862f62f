use model::{JOINT_NAMES, ModelError, RobotModel, Side};

fn default_text() -> String {
    model::DEFAULT_URDF.to_string()
}

#[test]
fn shipped_biped_matches_table_one() {
    let m = RobotModel::default_biped();
    assert_eq!(m.links.len(), 13);
    // Table I: 43 + 2 (10 + 5.7 + 3.3) = 81 kg, plus 6 light frames of 0.05 kg.
    assert!((m.total_mass() - 81.3).abs() < 1e-12, "{}", m.total_mass());
    let trunk = &m.links[RobotModel::ROOT];
    assert_eq!(trunk.name, "trunk");
    assert!((trunk.inertia[(1, 1)] - 1.69).abs() < 1e-12);
    assert!((m.trunk_com_height() - 0.25).abs() < 1e-12);
    for s in Side::BOTH {
        let leg = m.legs[s.index()];
        assert!((leg.thigh - 0.30).abs() < 1e-12 && (leg.shin - 0.30).abs() < 1e-12);
        let sole = m.soles[s.index()];
        assert!((sole.l_an - 0.10).abs() < 1e-12, "l_an {}", sole.l_an);
        assert!((sole.l_ab - 0.10).abs() < 1e-12);
        assert!((sole.l_af - 0.13).abs() < 1e-12);
        assert_eq!(m.links[m.feet[s.index()]].contacts.len(), 4);
    }
    for (i, n) in JOINT_NAMES.iter().enumerate() {
        assert_eq!(&m.actuated_joint(i).name, n);
    }
}

#[test]
fn com_by_hand_at_zero_posture() {
    let m = RobotModel::default_biped();
    let poses = m.forward_kinematics(&nalgebra::Isometry3::identity(), &[0.0; 12]);
    let com = m.center_of_mass(&poses);
    // z: trunk 43*0.25, thighs 2*10*(-0.15), shins 2*5.7*(-0.45), feet 2*3.3*(-0.67),
    // hip frames 4*0.05*0, ankle frames 2*0.05*(-0.6).
    let z = (43.0 * 0.25 - 20.0 * 0.15 - 11.4 * 0.45 - 6.6 * 0.67 - 0.1 * 0.6) / 81.3;
    let x = 6.6 * 0.015 / 81.3;
    assert!((com.z - z).abs() < 1e-12, "{} vs {}", com.z, z);
    assert!((com.x - x).abs() < 1e-12 && com.y.abs() < 1e-12);
}

#[test]
fn inertial_rpy_is_applied() {
    let text = default_text().replacen(
        r#"<origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="43.0"/>"#,
        r#"<origin xyz="0 0 0.25" rpy="0 0 1.5707963267948966"/>
      <mass value="43.0"/>"#,
        1,
    );
    let m = RobotModel::from_urdf_str(&text, "rpy.urdf").expect("loads");
    let i = m.links[0].inertia;
    // Yaw by 90°: the x and y principal moments swap.
    assert!(
        (i[(0, 0)] - 1.69).abs() < 1e-9 && (i[(1, 1)] - 1.50).abs() < 1e-9,
        "{i}"
    );
}

fn load_err(text: &str) -> String {
    match RobotModel::from_urdf_str(text, "bad.urdf") {
        Ok(_) => panic!("should be rejected"),
        Err(e) => {
            let s = e.to_string();
            assert!(s.starts_with("bad.urdf: "), "message names the file: {s}");
            s
        }
    }
}

#[test]
fn missing_joint_is_named() {
    let t = default_text().replace("name=\"r_knee\"", "name=\"r_knee_joint\"");
    let e = load_err(&t);
    assert!(
        e.contains("r_knee_joint") && e.contains("is of type revolute")
            || e.contains("missing joint <joint name=\"r_knee\">"),
        "{e}"
    );
}

#[test]
fn non_revolute_leg_joint() {
    let t = default_text().replacen(
        r#"<joint name="l_knee" type="revolute">"#,
        r#"<joint name="l_knee" type="continuous">"#,
        1,
    );
    let e = load_err(&t);
    assert!(e.contains("l_knee") && e.contains("continuous"), "{e}");
}

#[test]
fn link_without_inertial() {
    let mut t = default_text();
    let start = t.find("<link name=\"l_shin\">").unwrap();
    let a = start + t[start..].find("<inertial>").unwrap();
    let b = a + t[a..].find("</inertial>").unwrap() + "</inertial>".len();
    t.replace_range(a..b, "");
    let e = load_err(&t);
    assert!(e.contains("l_shin") && e.contains("no <inertial>"), "{e}");
}

#[test]
fn negative_mass_and_bad_inertia() {
    let t = default_text().replacen("<mass value=\"10.0\"/>", "<mass value=\"-1\"/>", 1);
    let e = load_err(&t);
    assert!(e.contains("l_thigh") && e.contains("mass"), "{e}");
    let t = default_text().replacen(r#"ixx="0.02" ixy="0""#, r#"ixx="-0.02" ixy="0""#, 1);
    let e = load_err(&t);
    assert!(e.contains("positive definite"), "{e}");
}

#[test]
fn malformed_xml() {
    let e = load_err("<robot name=\"x\"><link name=\"a\"></robot>");
    assert!(e.contains("malformed URDF"), "{e}");
}

#[test]
fn ik_incompatible_leg() {
    let t = default_text().replacen(
        r#"<origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>"#,
        r#"<origin xyz="0.05 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>"#,
        1,
    );
    let e = load_err(&t);
    assert!(e.contains("l_knee") && e.contains("straight down"), "{e}");
}

#[test]
fn sole_needs_spheres() {
    let t = default_text().replacen(
        r#"<geometry><sphere radius="0.02"/></geometry>
    </collision>"#,
        r#"<geometry><box size="0.1 0.1 0.1"/></geometry>
    </collision>"#,
        1,
    );
    let e = load_err(&t);
    assert!(e.contains("l_foot") && e.contains("sphere"), "{e}");
}

#[test]
fn missing_mesh_file_is_named() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("mesh");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let t = default_text().replacen(
        r#"<geometry><box size="0.20 0.30 0.50"/></geometry>"#,
        r#"<geometry><mesh filename="meshes/trunk.stl"/></geometry>"#,
        1,
    );
    let p = dir.join("robot.urdf");
    std::fs::write(&p, t).unwrap();
    let e = RobotModel::from_urdf_file(&p).unwrap_err();
    assert!(matches!(e, ModelError::Structure { .. }));
    let s = e.to_string();
    assert!(s.contains("trunk.stl") && s.contains("trunk"), "{s}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unreadable_file() {
    let e = RobotModel::from_urdf_file("/nonexistent/robot.urdf").unwrap_err();
    assert!(e.to_string().contains("/nonexistent/robot.urdf"));
}
