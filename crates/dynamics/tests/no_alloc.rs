//! Proves that the hot-path algorithms allocate nothing after `Data::new`, with a counting global
//! allocator (this test binary only).

use nalgebra::Vector3;
use tomp_dynamics::*;
use tomp_test_support::{CountingAllocator, allocations};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const URDF: &str = r#"<robot name="three">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 0 0.05" rpy="0.2 0.1 0"/><mass value="2"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.025"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.2 0 0"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="0.012"/></inertial></link>
  <link name="c"><inertial><origin xyz="0 0.05 0"/><mass value="0.5"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/><dynamics damping="0.1" friction="0.3"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.3"/>
    <axis xyz="0.6 0.8 0"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j3" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="0.4 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="10" velocity="2"/></joint>
</robot>"#;

#[test]
fn hot_paths_do_not_allocate() {
    let mut model = Model::from_urdf_str(URDF).unwrap();
    model
        .set_friction(Friction::Smooth {
            velocity_scale: 0.1,
        })
        .unwrap();
    let mut data = Data::new(&model);
    let (q, qd, qdd) = ([0.1, 0.2, 0.3], [0.4, -0.5, 0.6], [1.0, 2.0, -3.0]);
    let mut out = [0.0; 3];
    let payload = Payload::point_mass(1.0, Vector3::new(0.0, 0.0, 0.1));
    let before = allocations();
    let mut acc = 0.0;
    for _ in 0..3 {
        model.set_payload(&payload).unwrap();
        acc += rnea(&model, &mut data, &q, &qd, &qdd)[0];
        acc += gravity(&model, &mut data, &q)[0];
        acc += nonlinear_effects(&model, &mut data, &q, &qd)[0];
        acc += crba(&model, &mut data, &q)[(0, 0)];
        acc += aba(&model, &mut data, &q, &qd, &qdd)[0];
        compute_rnea_derivatives(&model, &mut data, &q, &qd, &qdd);
        acc += data.dtau_dq[(0, 1)];
        forward_kinematics(&model, &mut data, &q);
        acc += tool_pose(&model, &mut data, &q).translation.x;
        acc += jacobian(&model, &mut data, &q)[(0, 0)];
        friction_torque(&model, &qd, &mut out);
        acc += kinetic_energy(&model, &mut data, &q, &qd) + potential_energy(&model, &mut data, &q);
    }
    let after = allocations();
    assert!(acc.is_finite());
    assert_eq!(
        after - before,
        0,
        "hot paths allocated {} times",
        after - before
    );
}
