//! `plan_into` allocates nothing after warm-up (counting global allocator).

mod common;

use tomp_test_support::CountingAllocator;

#[global_allocator]
static A: CountingAllocator = CountingAllocator;

#[test]
fn plan_into_allocates_nothing_after_warm_up() {
    let model = common::standin();
    let planner = tomp_planner::Planner::from_trained(model.clone()).unwrap();
    let strict = planner
        .clone()
        .with_settings(tomp_planner::PlanSettings {
            torque_margin: 0.0,
            ..Default::default()
        })
        .unwrap();
    let qs = common::queries(20, 21);
    for p in [&planner, &strict] {
        let mut s = p.scratch();
        let mut o = p.output();
        p.plan_into(&qs[0], &mut s, &mut o).unwrap();
        tomp_test_support::start_window();
        for q in &qs {
            p.plan_into(q, &mut s, &mut o).unwrap();
            assert_eq!(o.source, tomp_planner::Source::Learned);
        }
        let n = tomp_test_support::stop_window();
        assert_eq!(n, 0, "{n} allocations in {} plans", qs.len());
    }
}
