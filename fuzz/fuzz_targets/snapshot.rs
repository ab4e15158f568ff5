//! libFuzzer target: the recovery-journal reader of `meshcolors_io::fuzz` (the same dispatch the
//! stable fuzzer and the regression replay use; checksums are sealed again first).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    drop(meshcolors_io::fuzz::run_target("snapshot", data));
});
