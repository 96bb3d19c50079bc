//! Stage **Texturing**: what needs the finished opaque image. Texture lookups are inputs of
//! the lighting equation (metallic-roughness, normal and occlusion maps; and for the classic
//! models `diffuse · texture + specular`), so Shading samples a surface's textures while it
//! shades it (the book allows the stages to be "slightly
//! permuted"), and no per-pixel lighting parts are handed over. What is left for this
//! stage is composing alpha-blended surfaces over the opaque image back to front: the blend
//! pass ([`crate::blending::blend_transparent`]), which lights each fragment with the shared
//! lighting model ([`crate::lighting::ShadeContext::surface_color`]). Texture sampling itself (wrap modes,
//! filters, sRGB decoding) is [`crate::sampling`], shared by every stage that samples.
