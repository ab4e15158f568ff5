//! The sub-texel precision of the device's bilinear filtering, measured with a two-texel ramp.
//! lavapipe's default sampler rounds weights to 8 fractional bits; with
//! `GALLIVM_PERF=no_aos_sampling` (set by the test script for a second run) they are exact.
#![expect(clippy::print_stderr, reason = "the measurement is reported")]

use meshcolors::atlas::TexelFormat;
use meshcolors_render::measure_subtexel_precision;
use meshcolors_tests::gpu;

#[test]
fn subtexel_precision_is_measured_and_plausible() {
    let exact_requested = std::env::var("GALLIVM_PERF").is_ok_and(|v| v.contains("no_aos_sampling"));
    for format in TexelFormat::ALL {
        let p = measure_subtexel_precision(gpu(), format).unwrap();
        eprintln!("sub-texel precision, {}: {p:?} (GALLIVM_PERF no_aos_sampling: {exact_requested})", format.name());
        match p.bits {
            Some(bits) => {
                assert!(!exact_requested, "exact weights were requested but the sampler quantises to {bits} bits");
                assert!((4..=11).contains(&bits), "{bits} bits");
                // The ramp's texels differ by 1 along x; its y weight is 0, so one lerp rounds.
                let bound = p.error_bound(1.0, 0.0) - p.result_step.unwrap_or(0.0) / 2.0;
                assert!(p.max_error <= bound + 1e-6, "max error {} above {bound} ({bits} bits)", p.max_error);
            }
            None => assert!(p.max_error < 1e-5, "exact weights, max error {}", p.max_error),
        }
    }
}
