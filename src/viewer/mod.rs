//! `glint view`: an interactive window over the GPU renderer.
