// glTF skinning (compile/gltf_objects.py): each joint's matrix (world of the joint times its
// inverse bind matrix, in the model file's space) as three vec4 rows of its affine part;
// a vertex is moved by the weighted sum of its joints' matrices (JOINTS_0/WEIGHTS_0, and
// JOINTS_1/WEIGHTS_1 when SKINNED is 8).

// The including vertex shader declares in_joints0/1 and in_weights0/1 (include/mesh_inputs.glsl).
uniform vec4 u_joints[3 * JOINT_COUNT];

mat4 joint_matrix(float j) {
    int k = 3 * int(j + 0.5);
    return transpose(mat4(u_joints[k], u_joints[k + 1], u_joints[k + 2], vec4(0.0, 0.0, 0.0, 1.0)));
}

mat4 skin_matrix() {
    mat4 m = in_weights0.x * joint_matrix(in_joints0.x) + in_weights0.y * joint_matrix(in_joints0.y)
           + in_weights0.z * joint_matrix(in_joints0.z) + in_weights0.w * joint_matrix(in_joints0.w);
#if SKINNED > 4
    m += in_weights1.x * joint_matrix(in_joints1.x) + in_weights1.y * joint_matrix(in_joints1.y)
       + in_weights1.z * joint_matrix(in_joints1.z) + in_weights1.w * joint_matrix(in_joints1.w);
#endif
    return m;
}
