use model::{RobotModel, Terrain};
use planner::{GaitParams, Planner};

#[test]
fn explore_default() {
    let m = RobotModel::default_biped();
    let mut g = GaitParams::paper_fig5();
    if std::env::var("APART").is_ok() {
        g.start_stance = planner::Stance::FeetApart;
    }
    let p = Planner::plan(&m, &g, &Terrain::flat());
    match &p {
        Ok(p) => {
            println!(
                "optimum {:?} steady {} min {} at {} evals {}",
                p.optimum(),
                p.steady_margin(),
                p.min_margin(),
                p.min_margin_time(),
                p.search_evaluations()
            );
            println!("peak {} drift {:?}", p.peak_swing_height(), p.pivot_drift());
            let mut t = 0.0;
            while t < p.duration() {
                let s = p.sample(t);
                println!(
                    "{t:.2} {:?} {:?} step {} hip {:.3} {:.3} {:.3} zmp {:.3} {:.3} m {:.4}",
                    s.phase,
                    s.support,
                    s.step,
                    s.hip.x,
                    s.hip.y,
                    s.hip.z,
                    s.zmp.x,
                    s.zmp.y,
                    s.margin
                );
                t += 0.1;
            }
        }
        Err(e) => println!("error {e}"),
    }
}
