//! Pipelines take their layouts from the shader's SPIR-V (bindings, push
//! constants, workgroup size) and the host names a shader's resources only
//! where it binds them: a name the shader lacks, a resource of the shader's
//! left out, one named twice, or one of the wrong kind is refused when
//! bound, naming the shader and the binding.

mod common;

use caustics::gpu::{
    Binding, Buffer, BufferUsage, ComputePipeline, GpuError, MemoryKind, StorageImage,
};
use caustics::shaders;
use common::validated;

/// Binds test_fill's resources by `names` (a buffer each, or the image),
/// under the validation layer (a refused bind leaves no message either);
/// the panic's message if the bind is refused.
fn bind(names: &[&str], image: bool) -> Result<(), String> {
    validated(|ctx| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let pipeline = ComputePipeline::new(ctx, "test fill", shaders::TEST_FILL, &[]).unwrap();
            let buffer =
                Buffer::new(ctx, "b", 16, BufferUsage::STORAGE, MemoryKind::DeviceLocal).unwrap();
            let target = StorageImage::new(ctx, "image", 4, 4).unwrap();
            let resource = if image {
                Binding::Image(&target)
            } else {
                Binding::Buffer(&buffer)
            };
            let named: Vec<(&str, Binding)> = names.iter().map(|n| (*n, resource)).collect();
            let _: Result<(), GpuError> = ctx.submit_and_wait(|rec| {
                rec.bind(&pipeline, &named, &[0; 8]);
                Ok(())
            });
        }))
        .map_err(|panic| panic.downcast_ref::<String>().cloned().unwrap_or_default())
    })
}

#[test]
fn the_pipeline_reads_its_layout_from_the_shader() {
    validated(|ctx| {
        let fill = ComputePipeline::new(ctx, "test fill", shaders::TEST_FILL, &[]).unwrap();
        assert_eq!(fill.local_size(), [caustics::abi::LINEAR_GROUP, 1, 1]);
        assert_eq!(fill.groups_for([65, 1, 1]), [2, 1, 1]);
        let trace = ComputePipeline::new(ctx, "trace", shaders::PHOTON_TRACE, &[]).unwrap();
        let side = caustics::abi::WORKGROUP_SIDE;
        assert_eq!(trace.local_size(), [side, side, 1]);
    });
}

#[test]
fn names_that_disagree_with_the_shader_are_refused_when_bound() {
    assert_eq!(bind(&["Values"], false), Ok(()));
    let misspelled = bind(&["Value"], false).unwrap_err();
    assert!(
        misspelled.contains("test fill") && misspelled.contains("`Value`"),
        "{misspelled}"
    );
    assert!(
        misspelled.contains("Values"),
        "lists what the shader has: {misspelled}"
    );
    let missing = bind(&[], false).unwrap_err();
    assert!(
        missing.contains("`Values`") && missing.contains("not bound"),
        "{missing}"
    );
    let extra = bind(&["Values", "Extra"], false).unwrap_err();
    assert!(extra.contains("`Extra`"), "{extra}");
    let twice = bind(&["Values", "Values"], false).unwrap_err();
    assert!(twice.contains("twice"), "{twice}");
}

#[test]
fn the_layouts_come_from_the_shaders() {
    // Every pipeline of a frame is made from names alone: the staged pass 2
    // (four shaders), the GPU sort (seven) and the photon pass.
    let frame = validated(|ctx| {
        let settings = caustics::Settings {
            pass2: caustics::Pass2::Staged,
            ..common::small_settings()
        };
        let scene = caustics::Scene::pool(caustics::LightChoice::Rect);
        let mut renderer = caustics::Renderer::new(ctx, &scene, &settings).unwrap();
        renderer.render().unwrap()
    });
    assert!(frame.radiance.iter().any(|p| p[0] > 0.0));
}

#[test]
fn a_resource_of_the_wrong_kind_is_refused_when_bound() {
    let text = bind(&["Values"], true).unwrap_err();
    assert!(
        text.contains("test fill") && text.contains("`Values`"),
        "{text}"
    );
}
