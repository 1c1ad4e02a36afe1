//! Pipelines take their bindings from the shader's SPIR-V and the host binds
//! resources by the names the shader declares: a name the shader lacks, a
//! resource of the shader's the host leaves out, or one named twice, is an
//! error when the pipeline is made, naming the shader and the binding; a
//! resource of the wrong kind is refused when bound.

mod common;

use caustics::gpu::{
    Binding, Buffer, BufferUsage, ComputePipeline, GpuError, MemoryKind, StorageImage,
};
use caustics::shaders;
use common::validated;

fn make(names: &[&str]) -> Result<(), String> {
    validated(|ctx| {
        ComputePipeline::new(ctx, "test fill", shaders::TEST_FILL, names, 8, &[])
            .map(|_| ())
            .map_err(|e| e.to_string())
    })
}

#[test]
fn names_that_disagree_with_the_shader_fail_pipeline_creation() {
    assert_eq!(make(&["Values"]), Ok(()));
    let misspelled = make(&["Value"]).unwrap_err();
    assert!(
        misspelled.contains("test fill") && misspelled.contains("`Value`"),
        "{misspelled}"
    );
    assert!(
        misspelled.contains("Values"),
        "lists what the shader has: {misspelled}"
    );
    let missing = make(&[]).unwrap_err();
    assert!(
        missing.contains("`Values`") && missing.contains("not bound"),
        "{missing}"
    );
    let extra = make(&["Values", "Extra"]).unwrap_err();
    assert!(extra.contains("`Extra`"), "{extra}");
    let twice = make(&["Values", "Values"]).unwrap_err();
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
    let result = std::panic::catch_unwind(|| {
        let ctx = caustics::gpu::Context::new(&caustics::gpu::ContextOptions {
            validation: false,
            device_name: None,
        })
        .unwrap();
        let pipeline =
            ComputePipeline::new(&ctx, "test fill", shaders::TEST_FILL, &["Values"], 8, &[])
                .unwrap();
        let image = StorageImage::new(&ctx, "image", 4, 4).unwrap();
        let _buffer = Buffer::new(
            &ctx,
            "unused",
            16,
            BufferUsage::STORAGE,
            MemoryKind::DeviceLocal,
        )
        .unwrap();
        let _: Result<(), GpuError> = ctx.submit_and_wait(|rec| {
            rec.bind(&pipeline, &[("Values", Binding::Image(&image))], &[0; 8]);
            Ok(())
        });
    });
    let message = result.unwrap_err();
    let text = message
        .downcast_ref::<String>()
        .cloned()
        .unwrap_or_default();
    assert!(
        text.contains("test fill") && text.contains("`Values`"),
        "{text}"
    );
}
