//! Every limit `ImageDesc::impossibility` enforces, at its boundary: the
//! bound itself is accepted and one past it is refused, naming the field.
//! (A check that accepted the full mip chain plus one passed every earlier
//! case, which tried only values far beyond the limits.)

use ash::vk;
use vkao::graph::{ImageDesc, UNIVERSAL_IMAGE_BOUNDS};

fn refused_field(desc: ImageDesc) -> Option<&'static str> {
    desc.impossibility().map(|p| p.field)
}

fn volume(w: u32, h: u32, d: u32) -> ImageDesc {
    let mut desc = ImageDesc::new_2d(w, h, vk::Format::R8_UNORM);
    desc.extent.depth = d;
    desc
}

#[test]
fn the_full_mip_chain_is_accepted_and_one_more_mip_refused() {
    for (w, h, d, chain) in [
        (1, 1, 1, 1),
        (2, 1, 1, 2),
        (16, 16, 1, 5),
        (17, 9, 1, 5),
        (1920, 1080, 1, 11),
        (1, 65536, 1, 17),
        (8, 8, 64, 7),
    ] {
        let desc = volume(w, h, d);
        assert_eq!(desc.full_mip_chain(), chain, "{w}x{h}x{d}");
        assert_eq!(refused_field(desc.with_mips(chain)), None, "{w}x{h}x{d}");
        assert_eq!(
            refused_field(desc.with_mips(chain + 1)),
            Some("mip_levels"),
            "{w}x{h}x{d} with {} mips",
            chain + 1
        );
    }
}

#[test]
fn each_dimension_is_accepted_at_its_bound_and_refused_one_past_it() {
    let b = UNIVERSAL_IMAGE_BOUNDS;
    let cases = [
        (volume(b.dimension_2d, 1, 1), "extent.width"),
        (volume(1, b.dimension_2d, 1), "extent.height"),
        (volume(b.dimension_3d, 1, 2), "extent.width"),
        (volume(1, b.dimension_3d, 2), "extent.height"),
        (volume(1, 1, b.dimension_3d), "extent.depth"),
    ];
    for (at_bound, field) in cases {
        assert_eq!(refused_field(at_bound), None, "{at_bound:?}");
        let mut past = at_bound;
        match field {
            "extent.width" => past.extent.width += 1,
            "extent.height" => past.extent.height += 1,
            _ => past.extent.depth += 1,
        }
        assert_eq!(refused_field(past), Some(field), "{past:?}");
    }
}

#[test]
fn layers_are_accepted_up_to_the_bound_and_a_layered_volume_is_refused() {
    let b = UNIVERSAL_IMAGE_BOUNDS;
    let flat = ImageDesc::new_2d(4, 4, vk::Format::R8_UNORM);
    assert_eq!(refused_field(flat.with_layers(b.array_layers)), None);
    assert_eq!(
        refused_field(flat.with_layers(b.array_layers + 1)),
        Some("array_layers")
    );
    assert_eq!(refused_field(volume(4, 4, 2).with_layers(1)), None);
    assert_eq!(
        refused_field(volume(4, 4, 2).with_layers(2)),
        Some("array_layers")
    );
}

#[test]
fn every_count_must_be_at_least_one_and_a_format_is_needed() {
    let one = ImageDesc::new_2d(1, 1, vk::Format::R8_UNORM);
    assert_eq!(refused_field(one), None);
    assert_eq!(refused_field(volume(0, 1, 1)), Some("extent.width"));
    assert_eq!(refused_field(volume(1, 0, 1)), Some("extent.height"));
    assert_eq!(refused_field(volume(1, 1, 0)), Some("extent.depth"));
    assert_eq!(refused_field(one.with_mips(0)), Some("mip_levels"));
    assert_eq!(refused_field(one.with_layers(0)), Some("array_layers"));
    assert_eq!(
        refused_field(ImageDesc::new_2d(1, 1, vk::Format::UNDEFINED)),
        Some("format")
    );
}
