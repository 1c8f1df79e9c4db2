#include "render/drawing.h"

#include <dlfcn.h>

#include <string>
#include <system_error>

namespace rolab::render {

namespace fs = std::filesystem;

fs::path drawingPluginPath() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw RenderError("render: cannot find the running executable (/proc/self/exe): " + ec.message());
  return exe.parent_path() / kDrawingPluginFile;
}

namespace {

const Drawing* load() {
  const fs::path path = drawingPluginPath();
  const std::string where = "render: drawing plugin " + path.string() + ": ";
  // RTLD_LOCAL: the plugin's symbols (and OpenCV's, OSMesa's) stay out of the global scope, so
  // nothing loaded later binds to them by accident. RTLD_NOW: a plugin with a missing library or
  // symbol fails here, with the loader's message, rather than in the middle of a run.
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = dlerror();
    std::error_code ec;
    const bool exists = fs::exists(path, ec);
    throw RenderError(where + (exists ? "cannot be loaded: " + std::string(why ? why : "unknown error")
                                      : std::string("not found (it is built with rolab, target rolab_render_plugin, "
                                                    "and must lie beside the executable)")));
  }
  // The handle is never closed: the factory, the objects it made and the libraries it pulled in
  // live until the process ends (unloading Mesa or FFmpeg mid-process is not safe).
  auto entry = reinterpret_cast<DrawingEntryPoint>(dlsym(handle, kDrawingEntryPoint));
  if (entry == nullptr) throw RenderError(where + "has no " + kDrawingEntryPoint + " (not a rolab drawing plugin)");
  const Drawing* d = entry(kDrawingAbi);
  if (d == nullptr) {
    throw RenderError(where + "was built for another interface version than this executable (" +
                      std::to_string(kDrawingAbi) + "); rebuild both");
  }
  return d;
}

}  // namespace

const Drawing& drawing() {
  // Thread-safe, and a load that throws leaves it uninitialized, so the next call tries again.
  static const Drawing* const loaded = load();
  return *loaded;
}

}  // namespace rolab::render
