use sim_core::world::{World, WorldConfig};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |i: usize, d: f64| args.get(i).map(|s| s.parse().unwrap()).unwrap_or(d);
    let gap = get(1, 0.13);
    let moment = get(2, -0.3);
    let epm = get(3, 100.0);
    let substeps = get(4, 20.0) as usize;
    let spacing = get(5, 0.015);
    let mut cfg = WorldConfig::default();
    cfg.actuator.gap_m = gap;
    cfg.physics.capsule_moment_am2 = moment;
    cfg.physics.epm_moment_am2 = [0.0, 0.0, -epm];
    cfg.physics.substeps = substeps;
    let mut w = World::new(&cfg).unwrap();
    let (lo, hi) = w.mesh().bounds();
    // boustrophedon waypoints for the magnet over the footprint
    let mut wps = vec![];
    let mut x = lo.x + 0.01;
    let mut up = true;
    while x < hi.x - 0.005 {
        if up { wps.push((x, lo.y + 0.01)); wps.push((x, hi.y - 0.01)); } else { wps.push((x, hi.y - 0.01)); wps.push((x, lo.y + 0.01)); }
        up = !up;
        x += spacing;
    }
    let mut magnet = w.magnet_position();
    let speed = 0.05;
    let t0 = std::time::Instant::now();
    let mut wi = 0;
    for k in 0..1500 {
        let (tx, ty) = wps[wi % wps.len()];
        let dx = tx - magnet.x; let dy = ty - magnet.y;
        let d = (dx*dx+dy*dy).sqrt();
        let stepd = speed * 0.1;
        if d <= stepd { magnet.x = tx; magnet.y = ty; wi += 1; } else { magnet.x += dx / d * stepd; magnet.y += dy / d * stepd; }
        magnet.z = w.capsule_state().position.z + gap;
        let r = w.step_with_magnet(magnet);
        if k % 150 == 149 {
            let s = w.capsule_state();
            let ax = s.camera_axis();
            println!("t={:.0} cap=({:.3},{:.3},{:.4}) axis=({:.2},{:.2},{:.2}) v={:.3} mag=({:.3},{:.3}) cov={:.2}", r.time_s, s.position.x, s.position.y, s.position.z, ax.x, ax.y, ax.z, s.linvel.norm(), magnet.x, magnet.y, r.coverage_pct);
        }
    }
    println!("1500 steps {:?} per step {:?}", t0.elapsed(), t0.elapsed() / 1500);
}
