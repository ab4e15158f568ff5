//! The native half of the wasm/native comparison: times every unit of
//! `meshcolors-bench-wasm` (median of 15 runs) and prints `name,seconds` lines as CSV.
//! `scripts/bench-wasm.sh` runs this and the same units in Node, and writes the report.
#![expect(clippy::print_stdout, reason = "a benchmark prints its figures")]

fn main() {
    println!("unit,native_s");
    for i in 0..meshcolors_bench_wasm::unit_count() {
        let mut t: Vec<f64> = (0..15)
            .map(|_| {
                let start = std::time::Instant::now();
                std::hint::black_box(meshcolors_bench_wasm::run_unit(i));
                start.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(f64::total_cmp);
        println!("{},{}", meshcolors_bench_wasm::unit_name(i), t[t.len() / 2]);
    }
}
