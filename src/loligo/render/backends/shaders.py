"""GLSL 330 programs of the GL back-end.

Matrices live in float textures, three RGBA texels (the rows of a 3x4 matrix) each, ``ROWS_PER_LINE`` to a
texture row: ``u_bones`` the scene graph's world matrices, ``u_skin`` the skin palette, ``u_shapes`` the object
matrices of the shapes. Instances live in ``u_instances``, one texel each (shape row, bone row, packed colour).
An instanced draw of range ``first .. first + count`` sets ``u_first`` and reads instance
``u_first + gl_InstanceID``.
"""

ROWS_PER_LINE = 1024  # matrices or instances per texture row

_COMMON = f"""
#version 330
const int PER_ROW = {ROWS_PER_LINE};
uniform mat4 u_view_proj;
uniform sampler2D u_bones;
uniform sampler2D u_skin;
uniform sampler2D u_instances;
uniform sampler2D u_shapes;
uniform int u_first;

mat4 fetch_matrix(sampler2D tex, int i) {{
    ivec2 at = ivec2((i % PER_ROW) * 3, i / PER_ROW);
    vec4 r0 = texelFetch(tex, at, 0), r1 = texelFetch(tex, at + ivec2(1, 0), 0), r2 = texelFetch(tex, at + ivec2(2, 0), 0);
    return transpose(mat4(r0, r1, r2, vec4(0.0, 0.0, 0.0, 1.0)));
}}

void fetch_instance(out mat4 shape, out vec3 color, out int bone) {{
    int i = u_first + gl_InstanceID;
    vec4 instance = texelFetch(u_instances, ivec2(i % PER_ROW, i / PER_ROW), 0);
    shape = fetch_matrix(u_shapes, int(instance.x));
    bone = int(instance.y);
    int rgb = int(instance.z);
    color = vec3((rgb >> 16) & 255, (rgb >> 8) & 255, rgb & 255) / 255.0;
}}
"""

SKINNED_VERTEX = (
    _COMMON
    + """
in vec3 in_position;
in vec3 in_normal;
in ivec4 in_joints;
in vec4 in_weights;
out vec3 v_world;
out vec3 v_normal;
out vec3 v_color;

void main() {
    mat4 shape; vec3 color; int bone;
    fetch_instance(shape, color, bone);
    mat4 skin = mat4(0.0);
    for (int k = 0; k < 4; ++k) {
        float w = in_weights[k];
        if (w > 0.0) {
            // A bone row below zero names a row of the skin palette (a skinned mesh), else a world matrix.
            skin += w * (bone < 0 ? fetch_matrix(u_skin, -1 - bone + in_joints[k])
                                  : fetch_matrix(u_bones, bone + in_joints[k]));
        }
    }
    mat4 model = skin * shape;
    vec4 world = model * vec4(in_position, 1.0);
    v_world = world.xyz;
    v_normal = mat3(model) * in_normal;
    v_color = color;
    gl_Position = u_view_proj * world;
}
"""
)

GROUND_VERTEX = (
    _COMMON
    + """
in vec3 in_position;
out vec3 v_world;
out vec3 v_color;

void main() {
    mat4 shape; vec3 color; int bone;
    fetch_instance(shape, color, bone);
    vec4 world = shape * vec4(in_position, 1.0);
    v_world = world.xyz;
    v_color = color;
    gl_Position = u_view_proj * world;
}
"""
)

_SHADE = """
#version 330
uniform vec3 u_eye;
uniform vec3 u_light;
uniform vec3 u_fog;
uniform float u_fog_distance;
uniform float u_alpha;
out vec4 f_color;

vec4 finish(vec3 linear, vec3 world) {
    float fog = clamp(length(world - u_eye) / u_fog_distance, 0.0, 1.0);
    vec3 c = mix(linear, u_fog, fog * fog);
    return vec4(pow(c, vec3(1.0 / 2.2)), u_alpha);
}
"""

SKINNED_FRAGMENT = (
    _SHADE
    + """
in vec3 v_world;
in vec3 v_normal;
in vec3 v_color;

void main() {
    vec3 n = normalize(v_normal);
    float diffuse = max(dot(n, u_light), 0.0);
    float sky = 0.5 + 0.5 * n.y;  // hemisphere ambient: lit from the sky above, the ground below
    f_color = finish(v_color * (0.25 + 0.3 * sky + 0.75 * diffuse), v_world);
}
"""
)

GROUND_FRAGMENT = (
    _SHADE
    + """
in vec3 v_world;
in vec3 v_color;

float grid(vec2 p, float spacing, float width) {
    vec2 q = p / spacing;
    vec2 d = abs(fract(q - 0.5) - 0.5) / fwidth(q);
    return 1.0 - clamp(min(d.x, d.y) - width, 0.0, 1.0);
}

void main() {
    float lines = max(grid(v_world.xz, 1.0, 0.0) * 0.5, grid(v_world.xz, 5.0, 0.5));
    f_color = finish(v_color * (1.0 - 0.45 * lines) * (0.35 + 0.65 * max(u_light.y, 0.0)), v_world);
}
"""
)

PROGRAMS = {"skinned": (SKINNED_VERTEX, SKINNED_FRAGMENT), "ground": (GROUND_VERTEX, GROUND_FRAGMENT)}
