// The optional vertex streams of a mesh (MeshData.vertex_array; compile/gltf_objects.py
// mesh_layout): declared by every surface-layout vertex shader, used where defines ask for them
// (glTF's second uv set, skinning), so any mesh's buffer may feed any of these programs.
in float in_color_alpha;   // glTF COLOR_0's alpha (VERTEX_ALPHA)
in vec2 in_uv1;
in vec4 in_joints0;
in vec4 in_weights0;
in vec4 in_joints1;
in vec4 in_weights1;
