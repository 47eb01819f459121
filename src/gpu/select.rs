//! Device choice, kept free of Vulkan calls so it can be unit-tested.

use ash::vk;

/// What selection needs to know of one physical device.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// `deviceName`.
    pub name: String,
    /// `deviceType`.
    pub device_type: vk::PhysicalDeviceType,
    /// Why it cannot be used, if it cannot.
    pub unusable: Option<String>,
}

fn rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

/// Picks a device: the first usable one whose name contains `filter`
/// (case-insensitive) when a filter is given, else a discrete GPU, then an
/// integrated or virtual one, then a CPU implementation such as lavapipe.
pub fn choose(candidates: &[Candidate], filter: Option<&str>) -> Result<usize, String> {
    let usable = |c: &&Candidate| c.unusable.is_none();
    if let Some(f) = filter.map(str::trim).filter(|f| !f.is_empty()) {
        let needle = f.to_lowercase();
        return candidates
            .iter()
            .enumerate()
            .filter(|(_, c)| c.name.to_lowercase().contains(&needle))
            .find(|(_, c)| usable(c))
            .map(|(i, _)| i)
            .ok_or_else(|| {
                match candidates
                    .iter()
                    .find(|c| c.name.to_lowercase().contains(&needle))
                {
                    Some(c) => format!(
                        "'{f}' matches '{}', which {}",
                        c.name,
                        c.unusable.as_deref().unwrap_or("is unusable")
                    ),
                    None => {
                        format!("'{f}' matches no device name; use part of one of the names below")
                    }
                }
            });
    }
    candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| usable(c))
        .min_by_key(|(i, c)| (rank(c.device_type), *i))
        .map(|(i, _)| i)
        .ok_or_else(|| {
            let why: Vec<String> = candidates
                .iter()
                .map(|c| format!("{}: {}", c.name, c.unusable.as_deref().unwrap_or("?")))
                .collect();
            if why.is_empty() {
                "the loader reports no devices; install mesa-vulkan-drivers for lavapipe".to_owned()
            } else {
                why.join("; ")
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(name: &str, t: vk::PhysicalDeviceType, ok: bool) -> Candidate {
        Candidate {
            name: name.into(),
            device_type: t,
            unusable: (!ok).then(|| "lacks Vulkan 1.3".into()),
        }
    }

    #[test]
    fn prefers_discrete_then_integrated_then_cpu() {
        let list = [
            c("llvmpipe (LLVM 15)", vk::PhysicalDeviceType::CPU, true),
            c("Intel UHD", vk::PhysicalDeviceType::INTEGRATED_GPU, true),
            c("NVIDIA H100", vk::PhysicalDeviceType::DISCRETE_GPU, true),
        ];
        assert_eq!(choose(&list, None), Ok(2));
        assert_eq!(choose(&list[..2], None), Ok(1));
        assert_eq!(choose(&list[..1], None), Ok(0));
    }

    #[test]
    fn filter_matches_names_case_insensitively() {
        let list = [
            c("NVIDIA H100", vk::PhysicalDeviceType::DISCRETE_GPU, true),
            c("llvmpipe (LLVM 15)", vk::PhysicalDeviceType::CPU, true),
        ];
        assert_eq!(choose(&list, Some("LLVMpipe")), Ok(1));
        assert_eq!(choose(&list, Some("nvidia")), Ok(0));
        assert!(choose(&list, Some("radeon"))
            .unwrap_err()
            .contains("matches no device"));
    }

    #[test]
    fn unusable_devices_are_skipped_and_explained() {
        let list = [
            c("Old GPU", vk::PhysicalDeviceType::DISCRETE_GPU, false),
            c("llvmpipe", vk::PhysicalDeviceType::CPU, true),
        ];
        assert_eq!(choose(&list, None), Ok(1));
        assert!(choose(&list, Some("old"))
            .unwrap_err()
            .contains("lacks Vulkan 1.3"));
        assert!(choose(&list[..1], None)
            .unwrap_err()
            .contains("Old GPU: lacks"));
        assert!(choose(&[], None)
            .unwrap_err()
            .contains("mesa-vulkan-drivers"));
    }
}
