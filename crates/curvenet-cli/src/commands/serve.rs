//! `curvenet edit`: serve the browser editor over one editing session (crate curvenet-editor).

use anyhow::Result;
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

pub const HELP: &str = "\
The page, its scripts and three.js are built into the binary: nothing is fetched. The server \
listens on 127.0.0.1 only and every request must carry the token in the printed URL. Edits stay \
in memory until Save; if the layer changed on disk since it was opened, Save refuses.

A character asset as handed over — a .usdz package or a binary crate file (.usdc, binary .usd) — opens as it is and is never rewritten: Save writes the new layer and, beside it, a stage file <layer stem>.stage.usda (rig.usda → rig.stage.usda) that sublayers it over the asset; the message after Save names it, and opening it shows the asset with the edits. A later `curvenet edit` on the asset with the same --layer continues through that stage file.

Examples:
  curvenet edit examples/arm/shot.usda --layer examples/arm/rig.usda
  curvenet edit examples/arm/shot.usda --layer examples/arm/rig.usda --anim-layer examples/arm/anim.usda
  curvenet edit shot.usda --layer rig_arms.usda --port 8765 --no-open
  curvenet edit CesiumMan.usdz --layer rig.usda     # Save writes rig.usda and rig.stage.usda";

#[derive(Args)]
pub struct EditArgs {
    /// The composed stage to edit.
    pub stage: PathBuf,
    /// The layer edits are saved to (default: the stage's root layer; a .usdz needs one); a new
    /// layer is created and sublayered into the root layer on Save — or, when the root is a .usdz
    /// or binary crate asset (never rewritten), into a new stage file beside the layer,
    /// <layer stem>.stage.usda.
    #[arg(long)]
    pub layer: Option<PathBuf>,
    /// The layer the animator mode keys adjustments in (created, and sublayered into the root
    /// layer or the stage file, on Save if new); without it the animator mode is off.
    #[arg(long)]
    pub anim_layer: Option<PathBuf>,
    /// The port to listen on (default: any free port).
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// Print the URL but do not open a browser.
    #[arg(long)]
    pub no_open: bool,
}

pub fn run(args: EditArgs) -> Result<ExitCode> {
    let server = curvenet_editor::Server::start(&curvenet_editor::Config {
        stage: args.stage.clone(),
        layer: args.layer.clone(),
        anim_layer: args.anim_layer.clone(),
        port: args.port,
    })?;
    let url = server.url();
    // The URL is the first line on stdout, for scripts and tests to read.
    println!("{url}");
    std::io::stdout().flush()?;
    eprintln!(
        "curvenet edit: editing {} at {url} (Ctrl+C stops; unsaved edits are lost)",
        args.stage.display()
    );
    if !args.no_open {
        if let Err(e) = webbrowser::open(&url) {
            eprintln!("curvenet: warning: cannot open a browser ({e}); open the URL above");
        }
    }
    server.run()?;
    Ok(ExitCode::SUCCESS)
}
