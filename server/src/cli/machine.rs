//! The machine a figure was measured on: CPU model, cores, and the vector instructions that
//! decide which matrix kernels ONNX inference runs (tract picks them at run time, so a learned
//! agent's episode can differ between machines while the physics does not).

/// What a figure was measured on, for people: `AMD EPYC (2 cores, AVX-512)`.
pub fn describe() -> String {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = model_name(&cpuinfo).unwrap_or("unknown CPU");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{model} ({cores} cores, {})", vector_tier())
}

/// The `model name` of the first processor in `/proc/cpuinfo` text.
fn model_name(cpuinfo: &str) -> Option<&str> {
    cpuinfo
        .lines()
        .filter_map(|l| l.split_once(':'))
        .find(|(key, _)| key.trim() == "model name")
        .map(|(_, value)| value.trim())
        .filter(|v| !v.is_empty())
}

/// The widest vector instruction set this CPU offers of those tract's kernels choose between.
fn vector_tier() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            "AVX-512"
        } else if std::is_x86_feature_detected!("fma") && std::is_x86_feature_detected!("avx2") {
            "AVX2 with FMA, no AVX-512"
        } else {
            "no AVX2 or FMA"
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        std::env::consts::ARCH
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_name_is_the_first_processors() {
        let text = "processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 9B45\n\
                    flags\t\t: fpu avx2\n\nprocessor\t: 1\nmodel name\t: other\n";
        assert_eq!(model_name(text), Some("AMD EPYC 9B45"));
        assert_eq!(model_name("processor\t: 0\nmodel name\t:\n"), None);
        assert_eq!(model_name(""), None);
    }

    #[test]
    fn the_description_names_cores_and_vector_instructions() {
        let d = describe();
        assert!(d.contains(" cores, "), "{d}");
        assert!(d.ends_with(&format!("{})", vector_tier())), "{d}");
    }
}
