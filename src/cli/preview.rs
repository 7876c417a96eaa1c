//! `bumpbake preview`: a lit preview of a normal map already baked.

use super::args::DeviceArgs;
use super::check_validation;
use crate::io::{self, same_file, AtomicFile, Content, Output};
use crate::job::{lighting, LightSpec, Origin, SpaceArg};
use crate::math::shading::{Space, View};
use crate::{Baker, Error};
use clap::Args;
use std::path::PathBuf;

/// Options of `bumpbake preview`.
#[derive(Debug, Args)]
pub struct PreviewArgs {
    /// A normal map written by bumpbake (EXR R,G,B in [-1,1], or an RGB PNG).
    normals: PathBuf,

    /// The preview PNG to write.
    #[arg(short, long = "output", value_name = "PREVIEW.png")]
    output: PathBuf,

    /// What the normals are relative to: tangent or object (a --surface sphere bake).
    #[arg(long, default_value = "tangent", value_name = "S")]
    space: SpaceArg,

    #[command(flatten)]
    light: LightSpec,

    #[command(flatten)]
    device: DeviceArgs,
}

/// Reads the map, renders it, writes the PNG atomically.
pub fn run(args: PreviewArgs) -> Result<(), Error> {
    Output::new(args.output.clone(), Content::Preview).check_extension().map_err(Error::Usage)?;
    if same_file(&args.normals, &args.output) {
        return Err(Error::Usage(format!("{}: output would overwrite the input", args.output.display())));
    }
    let space = match args.space {
        SpaceArg::Object => Space::Object,
        SpaceArg::Tangent => Space::Tangent,
    };
    let settings = lighting(&args.light, View::Plane, space, &Origin::Flags)?;
    // The normal-map reader every input takes (PNG, TIFF, OpenEXR by its own block reader).
    let (normals, _) = io::load_normal_map(&args.normals)?;
    let mut baker = Baker::new(&args.device.options(None))?;
    let image = baker.preview(&normals, &settings)?;
    check_validation(&baker)?;
    let mut file = AtomicFile::create(&args.output)?;
    io::write_rgba_png(&mut file, image.width, image.height, &image.pixels)?;
    file.commit()
}
