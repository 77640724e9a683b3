// A real driver's texture decoding and cube-map lookups, for the tests:
// uploads a KTX2's levels (or a cube's faces) to Mesa's llvmpipe through
// EGL (surfaceless: no display) and GLES 3, and writes what the driver
// returns, as float32 RGBA.
//
//   gl_sample 2d VKFORMAT W H LEVELS LEVEL0 .. OUT
//       every level L (each file its bytes) read back texel by texel with
//       texelFetch(tex, p, L): OUT<L>.bin, rows top (the file's first) down
//   gl_sample cube VKFORMAT N FACE0 .. FACE5 DIRS OUT
//       textureLod(cube, d, 0.0) at each direction of DIRS (float32 x y z)
//   gl_sample cubeuv W H ATLAS GLSL QUERIES OUT
//       three.js's textureCubeUV(envMap, d, r) (GLSL: its defines and
//       shader chunk) at each query of QUERIES (float32 x y z r) on the W x H
//       half-float RGBA atlas ATLAS (linear filtering, clamped, one level:
//       as three.js's PMREM render target)
//
// VKFORMAT is the KTX2's vkFormat; the driver decodes compressed blocks
// itself. Exit 77 when there is no GLES 3 context or no extension for the
// format (the tests then say so).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

// gl2ext.h needs gl3.h's types first.
// clang-format off
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>
#include <GLES2/gl2ext.h>
// clang-format on

namespace {

[[noreturn]] void die(int rc, const std::string& what)
{
    std::fprintf(stderr, "gl_sample: %s\n", what.c_str());
    std::exit(rc);
}

std::vector<unsigned char> slurp(const char* path)
{
    FILE* f = std::fopen(path, "rb");
    if (!f)
        die(1, std::string("cannot open ") + path);
    std::vector<unsigned char> b;
    unsigned char buf[65536];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0)
        b.insert(b.end(), buf, buf + n);
    std::fclose(f);
    return b;
}

void spit(const std::string& path, const std::vector<float>& v)
{
    FILE* f = std::fopen(path.c_str(), "wb");
    if (!f || std::fwrite(v.data(), 4, v.size(), f) != v.size() || std::fclose(f) != 0)
        die(1, "cannot write " + path);
}

void context()
{
    auto get_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    EGLDisplay dpy =
        get_display ? get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr)
                    : EGL_NO_DISPLAY;
    if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, nullptr, nullptr))
        die(77, "no surfaceless EGL display (Mesa's libegl-mesa0)");
    eglBindAPI(EGL_OPENGL_ES_API);
    // No window: the surfaceless platform has pbuffer configs only.
    const EGLint cfg_attr[] = { EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE,
                                EGL_PBUFFER_BIT, EGL_NONE };
    const EGLint ctx_attr[] = { EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0,
                                EGL_NONE };
    EGLConfig cfg;
    EGLint ncfg    = 0;
    EGLContext ctx = EGL_NO_CONTEXT;
    if (eglChooseConfig(dpy, cfg_attr, &cfg, 1, &ncfg) && ncfg > 0)
        ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, ctx_attr);
    if (ctx == EGL_NO_CONTEXT || !eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx))
        die(77, "no GLES 3 context");
}

bool has_extension(const char* name)
{
    const char* all = (const char*)glGetString(GL_EXTENSIONS);
    return all && std::strstr(all, name);
}

// How the driver takes a vkFormat: a compressed internal format (and the
// extension it needs), or an uncompressed one with its format and type.
struct GlFormat {
    GLenum internal = 0, format = 0, type = 0;
    const char* extension = nullptr;
    int block_w = 1, block_h = 1, bytes = 0; // per block (compressed) or texel
};

GlFormat gl_format(unsigned vk)
{
    const int astc[14][2] = { { 4, 4 },  { 5, 4 },   { 5, 5 },   { 6, 5 },  { 6, 6 },
                              { 8, 5 },  { 8, 6 },   { 8, 8 },   { 10, 5 }, { 10, 6 },
                              { 10, 8 }, { 10, 10 }, { 12, 10 }, { 12, 12 } };
    if (vk >= 157 && vk < 185) {
        const int i = int(vk - 157) / 2;
        return { GLenum((vk - 157) % 2 ? 0x93D0 + i : 0x93B0 + i),
                 0,
                 0,
                 "texture_compression_astc_ldr",
                 astc[i][0],
                 astc[i][1],
                 16 };
    }
    switch (vk) {
    case 9: return { GL_R8, GL_RED, GL_UNSIGNED_BYTE, nullptr, 1, 1, 1 };
    case 16: return { GL_RG8, GL_RG, GL_UNSIGNED_BYTE, nullptr, 1, 1, 2 };
    case 37: return { GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, nullptr, 1, 1, 4 };
    case 43: return { GL_SRGB8_ALPHA8, GL_RGBA, GL_UNSIGNED_BYTE, nullptr, 1, 1, 4 };
    case 76: return { GL_R16F, GL_RED, GL_HALF_FLOAT, nullptr, 1, 1, 2 };
    case 83: return { GL_RG16F, GL_RG, GL_HALF_FLOAT, nullptr, 1, 1, 4 };
    case 97: return { GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT, nullptr, 1, 1, 8 };
    case 109: return { GL_RGBA32F, GL_RGBA, GL_FLOAT, nullptr, 1, 1, 16 };
    case 122:
        return { GL_R11F_G11F_B10F, GL_RGB, GL_UNSIGNED_INT_10F_11F_11F_REV, nullptr, 1, 1, 4 };
    case 123: return { GL_RGB9_E5, GL_RGB, GL_UNSIGNED_INT_5_9_9_9_REV, nullptr, 1, 1, 4 };
    case 131: return { 0x83F0, 0, 0, "texture_compression_s3tc", 4, 4, 8 };
    case 132: return { 0x8C4C, 0, 0, "texture_compression_s3tc_srgb", 4, 4, 8 };
    case 137: return { 0x83F3, 0, 0, "texture_compression_s3tc", 4, 4, 16 };
    case 138: return { 0x8C4F, 0, 0, "texture_compression_s3tc_srgb", 4, 4, 16 };
    case 139: return { 0x8DBB, 0, 0, "texture_compression_rgtc", 4, 4, 8 };
    case 141: return { 0x8DBD, 0, 0, "texture_compression_rgtc", 4, 4, 16 };
    case 143: return { 0x8E8F, 0, 0, "texture_compression_bptc", 4, 4, 16 };
    case 144: return { 0x8E8E, 0, 0, "texture_compression_bptc", 4, 4, 16 };
    case 145: return { 0x8E8C, 0, 0, "texture_compression_bptc", 4, 4, 16 };
    case 146: return { 0x8E8D, 0, 0, "texture_compression_bptc", 4, 4, 16 };
    default: die(2, "vkFormat " + std::to_string(vk) + " is not in the table");
    }
}

// Uploads one image (a level, or a cube face) of w x h, checking its size.
void upload(GLenum target, int level, const GlFormat& f, int w, int h, const char* file)
{
    const std::vector<unsigned char> b = slurp(file);
    const long want =
        long((w + f.block_w - 1) / f.block_w) * ((h + f.block_h - 1) / f.block_h) * f.bytes;
    if (long(b.size()) != want)
        die(1, std::string(file) + " has " + std::to_string(b.size()) + " bytes, a "
                   + std::to_string(w) + "x" + std::to_string(h) + " image "
                   + std::to_string(want));
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    if (f.format == 0)
        glCompressedTexImage2D(target, level, f.internal, w, h, 0, GLsizei(b.size()), b.data());
    else
        glTexImage2D(target, level, GLint(f.internal), w, h, 0, f.format, f.type, b.data());
    if (glGetError() != GL_NO_ERROR)
        die(1, std::string("the driver refused ") + file);
}

GLuint shader(GLenum kind, const char* text)
{
    GLuint s = glCreateShader(kind);
    glShaderSource(s, 1, &text, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[1024];
        glGetShaderInfoLog(s, sizeof log, nullptr, log);
        die(1, std::string("shader: ") + log);
    }
    return s;
}

// Draws one triangle over a w x h float target with `fragment` and reads
// the target back, rows from the bottom (fragment y = 0) up.
std::vector<float> draw(const char* fragment, int w, int h,
                        void (*uniforms)(GLuint program, void* arg), void* arg)
{
    GLuint rb, fbo;
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, w, h);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        die(77, "no float framebuffer (EXT_color_buffer_float)");
    static const char* vs =
        "#version 300 es\n"
        "void main() {\n"
        "  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);\n"
        "  gl_Position = vec4(p, 0.0, 1.0);\n"
        "}\n";
    GLuint prog = glCreateProgram();
    glAttachShader(prog, shader(GL_VERTEX_SHADER, vs));
    glAttachShader(prog, shader(GL_FRAGMENT_SHADER, fragment));
    glLinkProgram(prog);
    glUseProgram(prog);
    uniforms(prog, arg);
    glViewport(0, 0, w, h);
    GLuint vao;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    std::vector<float> out(std::size_t(w) * std::size_t(h) * 4);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, out.data());
    if (glGetError() != GL_NO_ERROR)
        die(1, "reading the samples back failed");
    glDeleteFramebuffers(1, &fbo);
    glDeleteRenderbuffers(1, &rb);
    return out;
}

void nearest(GLenum target, int levels)
{
    glTexParameteri(target, GL_TEXTURE_MIN_FILTER,
                    levels > 1 ? GL_NEAREST_MIPMAP_NEAREST : GL_NEAREST);
    glTexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(target, GL_TEXTURE_MAX_LEVEL, levels - 1);
}

int level_uniform;
void set_2d(GLuint prog, void*)
{
    glUniform1i(glGetUniformLocation(prog, "tex"), 0);
    glUniform1i(glGetUniformLocation(prog, "level"), level_uniform);
}
void set_cube_uv(GLuint prog, void*)
{
    glUniform1i(glGetUniformLocation(prog, "envMap"), 0);
    glUniform1i(glGetUniformLocation(prog, "queries"), 1);
}

// The cubeuv mode (argv as in the usage above).
int cube_uv(char** argv)
{
    const int w = std::atoi(argv[2]), h = std::atoi(argv[3]);
    GLuint tex;
    glGenTextures(1, &tex);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, tex);
    const GlFormat half = { GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT, nullptr, 1, 1, 8 };
    upload(GL_TEXTURE_2D, 0, half, w, h, argv[4]);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    const std::vector<unsigned char> glsl = slurp(argv[5]);
    std::vector<unsigned char> q          = slurp(argv[6]);
    const int m = int(q.size() / 16), qw = std::min(m, 1024), qh = (m + qw - 1) / qw;
    q.resize(std::size_t(qw) * qh * 16, 0);
    GLuint qtex; // the queries, qw to a row
    glGenTextures(1, &qtex);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, qtex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, qw, qh, 0, GL_RGBA, GL_FLOAT, q.data());
    nearest(GL_TEXTURE_2D, 1);
    glActiveTexture(GL_TEXTURE0);
    // three.js's GLSL 3 prefix maps texture2D to texture.
    const std::string fs = std::string("#version 300 es\n"
                                       "precision highp float;\n"
                                       "precision highp int;\n"
                                       "#define texture2D texture\n"
                                       "uniform sampler2D envMap;\n"
                                       "uniform highp sampler2D queries;\n"
                                       "out vec4 colour;\n")
                           + std::string(glsl.begin(), glsl.end())
                           + "\nvoid main() {\n"
                             "  vec4 q = texelFetch(queries, ivec2(gl_FragCoord.xy), 0);\n"
                             "  colour = textureCubeUV(envMap, q.xyz, q.w);\n"
                             "}\n";
    std::vector<float> got = draw(fs.c_str(), qw, qh, set_cube_uv, nullptr);
    got.resize(std::size_t(m) * 4); // rows from the bottom: query order
    spit(argv[7], got);
    return 0;
}

void set_cube(GLuint prog, void*)
{
    glUniform1i(glGetUniformLocation(prog, "cube"), 0);
    glUniform1i(glGetUniformLocation(prog, "dirs"), 1);
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 3)
        die(2,
            "usage: gl_sample 2d VKFORMAT W H LEVELS LEVEL0.. OUT | cube VKFORMAT N FACE0..5 "
            "DIRS OUT | cubeuv W H ATLAS GLSL QUERIES OUT");
    const std::string mode = argv[1];
    context();
    if (mode == "cubeuv") {
        if (argc != 8)
            die(2, "cubeuv: W H ATLAS GLSL QUERIES OUT");
        return cube_uv(argv);
    }
    const GlFormat f = gl_format(unsigned(std::atol(argv[2])));
    if (f.extension && !has_extension(f.extension))
        die(77, std::string("the driver has no ") + f.extension);
    GLuint tex;
    glGenTextures(1, &tex);
    glActiveTexture(GL_TEXTURE0);
    if (mode == "2d") {
        const int w = std::atoi(argv[3]), h = std::atoi(argv[4]), levels = std::atoi(argv[5]);
        if (argc != 7 + levels || w < 1 || h < 1 || levels < 1)
            die(2, "2d: VKFORMAT W H LEVELS then one file per level, then OUT");
        glBindTexture(GL_TEXTURE_2D, tex);
        for (int l = 0; l < levels; ++l)
            upload(GL_TEXTURE_2D, l, f, std::max(1, w >> l), std::max(1, h >> l), argv[6 + l]);
        nearest(GL_TEXTURE_2D, levels);
        static const char* fs = "#version 300 es\n"
                                "precision highp float;\n"
                                "uniform highp sampler2D tex;\n"
                                "uniform int level;\n"
                                "out vec4 colour;\n"
                                "void main() {\n"
                                "  colour = texelFetch(tex, ivec2(gl_FragCoord.xy), level);\n"
                                "}\n";
        for (int l = 0; l < levels; ++l) {
            level_uniform = l;
            const int lw = std::max(1, w >> l), lh = std::max(1, h >> l);
            std::vector<float> got = draw(fs, lw, lh, set_2d, nullptr);
            spit(std::string(argv[6 + levels]) + std::to_string(l) + ".bin", got);
        }
        return 0;
    }
    if (mode != "cube" || argc != 12)
        die(2, "cube: VKFORMAT N FACE0..FACE5 DIRS OUT");
    const int n = std::atoi(argv[3]);
    glBindTexture(GL_TEXTURE_CUBE_MAP, tex);
    for (int face = 0; face < 6; ++face)
        upload(GL_TEXTURE_CUBE_MAP_POSITIVE_X + GLenum(face), 0, f, n, n, argv[4 + face]);
    nearest(GL_TEXTURE_CUBE_MAP, 1);
    std::vector<unsigned char> d = slurp(argv[10]);
    const int m                  = int(d.size() / 12);
    // The directions as a float texture, one texel each, in one row.
    GLuint dtex;
    glGenTextures(1, &dtex);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, dtex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, m, 1, 0, GL_RGB, GL_FLOAT, d.data());
    nearest(GL_TEXTURE_2D, 1);
    glActiveTexture(GL_TEXTURE0);
    static const char* fs = "#version 300 es\n"
                            "precision highp float;\n"
                            "uniform highp samplerCube cube;\n"
                            "uniform highp sampler2D dirs;\n"
                            "out vec4 colour;\n"
                            "void main() {\n"
                            "  vec3 d = texelFetch(dirs, ivec2(gl_FragCoord.x, 0), 0).xyz;\n"
                            "  colour = textureLod(cube, d, 0.0);\n"
                            "}\n";
    spit(argv[11], draw(fs, m, 1, set_cube, nullptr));
    return 0;
}
