// (C-style, compiled as C++: the project builds C++ only.)
/* A real driver's cube-map lookup, for the tests: uploads six faces to a
 * GLES 3 cube texture on Mesa's llvmpipe (EGL, surfaceless: no display)
 * and writes what textureLod(cube, d, 0.0) returns for each direction d.
 *
 *   cube_sample FORMAT N FACE0 .. FACE5 DIRS OUT
 *
 * FORMAT: rgba32f, rgba16f (the faces' raw texels), bc6h, bc6h-signed or
 * bc7 (their blocks, uploaded compressed: the driver decodes them). N: the
 * face size. FACEk: face k's bytes in KTX2's order +X -X +Y -Y +Z -Z.
 * DIRS: float32 x, y, z per direction; OUT: float32 RGBA per direction.
 * Exit 77 when no GLES 3 context can be made (the test then says so). */
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>
#include <GLES2/gl2ext.h>
#include <cstdio>
#include <cstdlib>
#include <cstring>

static void* slurp(const char* path, long* size)
{
    FILE* f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "cube_sample: cannot open %s\n", path);
        exit(1);
    }
    fseek(f, 0, SEEK_END);
    *size = ftell(f);
    fseek(f, 0, SEEK_SET);
    void* p = std::malloc((size_t)*size + 1);
    if (!p || fread(p, 1, (size_t)*size, f) != (size_t)*size) {
        fprintf(stderr, "cube_sample: cannot read %s\n", path);
        exit(1);
    }
    fclose(f);
    return p;
}

static GLuint shader(GLenum kind, const char* text)
{
    GLuint s = glCreateShader(kind);
    glShaderSource(s, 1, &text, NULL);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[1024];
        glGetShaderInfoLog(s, sizeof log, NULL, log);
        fprintf(stderr, "cube_sample: shader: %s\n", log);
        exit(1);
    }
    return s;
}

int main(int argc, char** argv)
{
    if (argc != 11) {
        fprintf(stderr, "usage: cube_sample FORMAT N FACE0..FACE5 DIRS OUT\n");
        return 2;
    }
    const char* format = argv[1];
    const int n        = atoi(argv[2]);
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    EGLDisplay dpy = get_display
                         ? get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL)
                         : EGL_NO_DISPLAY;
    if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, NULL, NULL)) {
        fprintf(stderr, "cube_sample: no surfaceless EGL display (Mesa's libegl-mesa0)\n");
        return 77;
    }
    eglBindAPI(EGL_OPENGL_ES_API);
    /* No window: the surfaceless platform has pbuffer configs only. */
    const EGLint cfg_attr[] = { EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE,
                                EGL_PBUFFER_BIT, EGL_NONE };
    EGLConfig cfg;
    EGLint ncfg = 0;
    const EGLint ctx_attr[] = { EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0,
                                EGL_NONE };
    EGLContext ctx = EGL_NO_CONTEXT;
    if (eglChooseConfig(dpy, cfg_attr, &cfg, 1, &ncfg) && ncfg > 0)
        ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, ctx_attr);
    if (ctx == EGL_NO_CONTEXT || !eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
        fprintf(stderr, "cube_sample: no GLES 3 context\n");
        return 77;
    }
    fprintf(stderr, "cube_sample: %s\n", (const char*)glGetString(GL_RENDERER));

    GLenum internal = 0, type = 0;
    int compressed = 0;
    long block_bytes = 16;
    if (!strcmp(format, "rgba32f"))
        internal = GL_RGBA32F, type = GL_FLOAT;
    else if (!strcmp(format, "rgba16f"))
        internal = GL_RGBA16F, type = GL_HALF_FLOAT;
    else if (!strcmp(format, "bc6h"))
        internal = 0x8E8F, compressed = 1; /* COMPRESSED_RGB_BPTC_UNSIGNED_FLOAT */
    else if (!strcmp(format, "bc6h-signed"))
        internal = 0x8E8E, compressed = 1; /* COMPRESSED_RGB_BPTC_SIGNED_FLOAT */
    else if (!strcmp(format, "bc7"))
        internal = 0x8E8C, compressed = 1; /* COMPRESSED_RGBA_BPTC_UNORM */
    else {
        fprintf(stderr, "cube_sample: unknown format %s\n", format);
        return 2;
    }
    if (compressed && !strstr((const char*)glGetString(GL_EXTENSIONS), "texture_compression_bptc")) {
        fprintf(stderr, "cube_sample: the driver has no BPTC\n");
        return 77;
    }
    GLuint tex;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_CUBE_MAP, tex);
    for (int f = 0; f < 6; ++f) {
        long size;
        void* data = slurp(argv[3 + f], &size);
        const long want = compressed ? (long)((n + 3) / 4) * ((n + 3) / 4) * block_bytes
                                     : (long)n * n * (type == GL_FLOAT ? 16 : 8);
        if (size != want) {
            fprintf(stderr, "cube_sample: %s has %ld bytes, a %dx%d %s face %ld\n", argv[3 + f],
                    size, n, n, format, want);
            return 1;
        }
        if (compressed)
            glCompressedTexImage2D(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f, 0, internal, n, n, 0,
                                   (GLsizei)size, data);
        else
            glTexImage2D(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f, 0, internal, n, n, 0, GL_RGBA, type,
                         data);
        free(data);
    }
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAX_LEVEL, 0);
    if (glGetError() != GL_NO_ERROR) {
        fprintf(stderr, "cube_sample: the driver refused the faces\n");
        return 1;
    }

    long dsize;
    float* dirs   = (float*)slurp(argv[9], &dsize);
    const int m   = (int)(dsize / 12);
    /* The directions as a float texture, one texel each, in one row. */
    GLuint dtex;
    glGenTextures(1, &dtex);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, dtex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, m, 1, 0, GL_RGB, GL_FLOAT, dirs);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    GLuint rb, fbo;
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, m, 1);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        fprintf(stderr, "cube_sample: no float framebuffer (EXT_color_buffer_float)\n");
        return 77;
    }
    const char* vs = "#version 300 es\n"
                     "void main() {\n"
                     "  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);\n"
                     "  gl_Position = vec4(p, 0.0, 1.0);\n"
                     "}\n";
    const char* fs = "#version 300 es\n"
                     "precision highp float;\n"
                     "uniform highp samplerCube cube;\n"
                     "uniform highp sampler2D dirs;\n"
                     "out vec4 colour;\n"
                     "void main() {\n"
                     "  vec3 d = texelFetch(dirs, ivec2(gl_FragCoord.x, 0), 0).xyz;\n"
                     "  colour = textureLod(cube, d, 0.0);\n"
                     "}\n";
    GLuint prog = glCreateProgram();
    glAttachShader(prog, shader(GL_VERTEX_SHADER, vs));
    glAttachShader(prog, shader(GL_FRAGMENT_SHADER, fs));
    glLinkProgram(prog);
    glUseProgram(prog);
    glUniform1i(glGetUniformLocation(prog, "cube"), 0);
    glUniform1i(glGetUniformLocation(prog, "dirs"), 1);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_CUBE_MAP, tex);
    glViewport(0, 0, m, 1);
    GLuint vao;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    float* out = (float*)std::malloc((size_t)m * 16);
    glReadPixels(0, 0, m, 1, GL_RGBA, GL_FLOAT, out);
    if (glGetError() != GL_NO_ERROR) {
        fprintf(stderr, "cube_sample: reading the samples back failed\n");
        return 1;
    }
    FILE* o = fopen(argv[10], "wb");
    if (!o || fwrite(out, 16, (size_t)m, o) != (size_t)m || fclose(o) != 0) {
        fprintf(stderr, "cube_sample: cannot write %s\n", argv[10]);
        return 1;
    }
    return 0;
}
