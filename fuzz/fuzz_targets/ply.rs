//! libFuzzer target: the `ply` reader of `meshcolors_io::fuzz` (the same dispatch the stable
//! fuzzer and the regression replay use).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    drop(meshcolors_io::fuzz::run_target("ply", data));
});
