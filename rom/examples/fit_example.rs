//! Fits the example dataset of `tests/data` and prints the report (a quick
//! look at the fit; `hoogoven fit` is the real interface).
fn main() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/example-dataset.json");
    let ds = hoogoven_rom::dataset::Dataset::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    let (m, r) = hoogoven_rom::fit::fit_dataset_with_report(&ds, &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    for g in &r.groups {
        println!(
            "{} runs {} chosen {:?} pts {} rows {} rounds {} viol {:e} it {}",
            g.name,
            g.n_runs,
            g.chosen,
            g.constraint_points,
            g.constraint_rows,
            g.exchange_rounds,
            g.max_violation,
            g.solver_iterations
        );
        for o in &g.heldout {
            println!("   {} rmse {:e} nrmse {:.4}", o.name, o.rmse, o.nrmse);
        }
    }
    println!("warnings {:?}\nfit time {:.3} s", r.warnings, r.fit_time_s);
    let mut ans = hoogoven_rom::Answer::EMPTY;
    let n = 200_000;
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for i in 0..n {
        let q = [0.001 + 0.001 * (i % 1000) as f64 / 1000.0, 3.0];
        m.query_into(std::hint::black_box(&q), &mut ans).unwrap();
        acc += ans.values()[0];
    }
    println!(
        "query latency {:.3} us (mean of {n}; checksum {acc:.6})",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let a = m.query(&[0.0015, 3.0]).unwrap();
    println!(
        "{}",
        serde_json::to_string(&hoogoven_rom::json::answer_json(&m, &[0.0015, 3.0], &a)).unwrap()
    );
}
