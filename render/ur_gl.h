/*
 * ur_gl.h - the GLES 3.0 entry points the renderer uses, loaded at run time
 * through the caller's getproc (eglGetProcAddress, glfwGetProcAddress,
 * OSMesaGetProcAddress), so the library links no GL library and runs on any
 * of them. Private to render/.
 */
#ifndef UR_GL_H
#define UR_GL_H

#define GL_GLES_PROTOTYPES 0
#include <GLES3/gl3.h>

#include "ur.h"

#define UR_GL_FUNCS(X)                                                                   \
    X(PFNGLGETERRORPROC, GetError)                                                       \
    X(PFNGLGETSTRINGPROC, GetString)                                                     \
    X(PFNGLGETINTEGERVPROC, GetIntegerv)                                                 \
    X(PFNGLENABLEPROC, Enable)                                                           \
    X(PFNGLDISABLEPROC, Disable)                                                         \
    X(PFNGLVIEWPORTPROC, Viewport)                                                       \
    X(PFNGLCLEARCOLORPROC, ClearColor)                                                   \
    X(PFNGLCLEARDEPTHFPROC, ClearDepthf)                                                 \
    X(PFNGLCLEARPROC, Clear)                                                             \
    X(PFNGLDEPTHFUNCPROC, DepthFunc)                                                     \
    X(PFNGLDEPTHMASKPROC, DepthMask)                                                     \
    X(PFNGLCULLFACEPROC, CullFace)                                                       \
    X(PFNGLFRONTFACEPROC, FrontFace)                                                     \
    X(PFNGLCOLORMASKPROC, ColorMask)                                                     \
    X(PFNGLPIXELSTOREIPROC, PixelStorei)                                                 \
    X(PFNGLGENTEXTURESPROC, GenTextures)                                                 \
    X(PFNGLDELETETEXTURESPROC, DeleteTextures)                                           \
    X(PFNGLBINDTEXTUREPROC, BindTexture)                                                 \
    X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                                             \
    X(PFNGLTEXIMAGE2DPROC, TexImage2D)                                                   \
    X(PFNGLTEXPARAMETERIPROC, TexParameteri)                                             \
    X(PFNGLGENBUFFERSPROC, GenBuffers)                                                   \
    X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                                             \
    X(PFNGLBINDBUFFERPROC, BindBuffer)                                                   \
    X(PFNGLBUFFERDATAPROC, BufferData)                                                   \
    X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                                         \
    X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)                                   \
    X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                                         \
    X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)                                 \
    X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray)                         \
    X(PFNGLVERTEXATTRIBDIVISORPROC, VertexAttribDivisor)                                 \
    X(PFNGLCREATESHADERPROC, CreateShader)                                               \
    X(PFNGLSHADERSOURCEPROC, ShaderSource)                                               \
    X(PFNGLCOMPILESHADERPROC, CompileShader)                                             \
    X(PFNGLGETSHADERIVPROC, GetShaderiv)                                                 \
    X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                                       \
    X(PFNGLDELETESHADERPROC, DeleteShader)                                               \
    X(PFNGLCREATEPROGRAMPROC, CreateProgram)                                             \
    X(PFNGLATTACHSHADERPROC, AttachShader)                                               \
    X(PFNGLLINKPROGRAMPROC, LinkProgram)                                                 \
    X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                                               \
    X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                                     \
    X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                                             \
    X(PFNGLUSEPROGRAMPROC, UseProgram)                                                   \
    X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                                   \
    X(PFNGLUNIFORM1IPROC, Uniform1i)                                                     \
    X(PFNGLUNIFORM1FPROC, Uniform1f)                                                     \
    X(PFNGLUNIFORM2IPROC, Uniform2i)                                                     \
    X(PFNGLUNIFORM2FPROC, Uniform2f)                                                     \
    X(PFNGLUNIFORM3FPROC, Uniform3f)                                                     \
    X(PFNGLUNIFORM4FPROC, Uniform4f)                                                     \
    X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)                                       \
    X(PFNGLDRAWELEMENTSPROC, DrawElements)                                               \
    X(PFNGLDRAWARRAYSINSTANCEDPROC, DrawArraysInstanced)                                 \
    X(PFNGLDRAWELEMENTSINSTANCEDPROC, DrawElementsInstanced)                             \
    X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                                         \
    X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                                   \
    X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                                         \
    X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer)                         \
    X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)                           \
    X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers)                                       \
    X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers)                                 \
    X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer)                                       \
    X(PFNGLRENDERBUFFERSTORAGEPROC, RenderbufferStorage)                                 \
    X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample)           \
    X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer)                                         \
    X(PFNGLREADPIXELSPROC, ReadPixels)                                                   \
    X(PFNGLREADBUFFERPROC, ReadBuffer)                                                   \
    X(PFNGLFINISHPROC, Finish)

typedef struct ur_gl {
#define UR_GL_MEMBER(type, name) type name;
    UR_GL_FUNCS(UR_GL_MEMBER)
#undef UR_GL_MEMBER
} ur_gl;

/* Load every entry point ("gl" + name); 0, or -1 naming the first missing. */
int ur_gl_load(ur_gl *gl, ur_getproc_fn getproc, char *err);

#endif
