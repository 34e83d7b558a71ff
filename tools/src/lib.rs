//! Image loading, metrics and tonemapping for TGA, PNG and multilayer OpenEXR.
