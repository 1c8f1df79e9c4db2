/// GifWriter: the file is a GIF89a whose header, frame count, sizes and delays are as documented,
/// its LZW data decodes (with an independent decoder here) to the palette-quantized pixels, and
/// identical frames give identical bytes.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "render/renderer.h"
#include "test_support.h"

namespace rolab::render {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int u16(const std::string& s, std::size_t at) {
  return static_cast<unsigned char>(s[at]) | (static_cast<unsigned char>(s[at + 1]) << 8);
}

/// A frame with structure at several scales: flat areas, a gradient, noise-like texture.
Image testFrame(int w, int h, int seed) {
  Image img;
  img.width = w;
  img.height = h;
  img.rgb.resize(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.at(x, y);
      p[0] = static_cast<std::uint8_t>(x < w / 3 ? 250 : (x * 255) / w);
      p[1] = static_cast<std::uint8_t>((y * 255) / h);
      p[2] = static_cast<std::uint8_t>(((x * 7 + y * 13 + seed * 31) * 2654435761u) >> 24);
    }
  }
  return img;
}

struct DecodedFrame {
  int delay = 0, left = 0, top = 0, width = 0, height = 0;
  std::vector<std::uint8_t> indices;
};

struct DecodedGif {
  int width = 0, height = 0;
  std::vector<std::uint8_t> palette;  // 256 x RGB
  bool loops = false;
  std::vector<DecodedFrame> frames;
};

/// Textbook GIF LZW decoder (written from the GIF89a specification, independently of the encoder).
std::vector<std::uint8_t> lzwDecode(const std::string& data, int min_code_size) {
  const int clear = 1 << min_code_size, end = clear + 1;
  std::vector<std::vector<std::uint8_t>> table;
  auto reset = [&] {
    table.assign(static_cast<std::size_t>(clear + 2), {});
    for (int i = 0; i < clear; ++i) table[static_cast<std::size_t>(i)] = {static_cast<std::uint8_t>(i)};
  };
  reset();
  int size = min_code_size + 1;
  std::size_t bitpos = 0;
  std::vector<std::uint8_t> out;
  int prev = -1;
  while (true) {
    if (bitpos + static_cast<std::size_t>(size) > data.size() * 8) {
      ADD_FAILURE() << "LZW data ended without the end code";
      return out;
    }
    int code = 0;
    for (int b = 0; b < size; ++b, ++bitpos) {
      code |= ((static_cast<unsigned char>(data[bitpos / 8]) >> (bitpos % 8)) & 1) << b;
    }
    if (code == clear) {
      reset();
      size = min_code_size + 1;
      prev = -1;
      continue;
    }
    if (code == end) break;
    std::vector<std::uint8_t> entry;
    if (code < static_cast<int>(table.size())) {
      entry = table[static_cast<std::size_t>(code)];
      if (prev >= 0) {
        auto e = table[static_cast<std::size_t>(prev)];
        e.push_back(entry.front());
        table.push_back(e);
      }
    } else if (code == static_cast<int>(table.size()) && prev >= 0) {
      entry = table[static_cast<std::size_t>(prev)];
      entry.push_back(entry.front());
      table.push_back(entry);
    } else {
      ADD_FAILURE() << "invalid LZW code " << code;
      return out;
    }
    out.insert(out.end(), entry.begin(), entry.end());
    prev = code;
    if (static_cast<int>(table.size()) == (1 << size) && size < 12) ++size;
  }
  return out;
}

DecodedGif parseGif(const std::string& s) {
  DecodedGif g;
  EXPECT_EQ(s.substr(0, 6), "GIF89a");
  g.width = u16(s, 6);
  g.height = u16(s, 8);
  const int flags = static_cast<unsigned char>(s[10]);
  EXPECT_EQ(flags & 0x80, 0x80) << "global colour table";
  const std::size_t table = 3u << ((flags & 7) + 1);
  g.palette.assign(s.begin() + 13, s.begin() + 13 + static_cast<std::ptrdiff_t>(table));
  std::size_t at = 13 + table;
  int delay = -1;
  auto subBlocks = [&](std::string* into) {
    while (true) {
      const std::size_t n = static_cast<unsigned char>(s.at(at++));
      if (n == 0) return;
      if (into) into->append(s, at, n);
      at += n;
    }
  };
  while (at < s.size()) {
    const char c = s[at++];
    if (c == ';') break;
    if (c == '!') {
      const int label = static_cast<unsigned char>(s[at++]);
      std::string body;
      subBlocks(&body);
      if (label == 0xF9) delay = u16(body, 1);
      if (label == 0xFF && body.rfind("NETSCAPE2.0", 0) == 0) g.loops = true;
    } else if (c == ',') {
      DecodedFrame f;
      f.left = u16(s, at), f.top = u16(s, at + 2), f.width = u16(s, at + 4), f.height = u16(s, at + 6);
      EXPECT_EQ(static_cast<unsigned char>(s[at + 8]) & 0x80, 0) << "no local colour table";
      at += 9;
      const int min_code = static_cast<unsigned char>(s[at++]);
      std::string data;
      subBlocks(&data);
      f.indices = lzwDecode(data, min_code);
      f.delay = delay;
      g.frames.push_back(std::move(f));
    } else {
      ADD_FAILURE() << "unexpected block byte " << int(static_cast<unsigned char>(c)) << " at " << at - 1;
      break;
    }
  }
  EXPECT_EQ(s.back(), ';') << "trailer";
  return g;
}

/// The palette colour the documentation promises for a pixel: nearest of 6, 7, 6 even levels.
Rgb quantized(const std::uint8_t* p) {
  auto q = [](int v, int levels) {
    const int i = (v * (levels - 1) + 127) / 255;
    return static_cast<std::uint8_t>(std::lround(i * 255.0 / (levels - 1)));
  };
  return {q(p[0], 6), q(p[1], 7), q(p[2], 6)};
}

TEST(GifWriter, HeaderFramesSizeDelayAndPixelsDecodeAsDocumented) {
  test::ScratchDir dir("gif");
  const auto path = dir.path() / "a.gif";
  constexpr int kW = 200, kH = 150;
  std::vector<Image> frames{testFrame(kW, kH, 1), testFrame(kW, kH, 2), testFrame(kW, kH, 3)};
  {
    GifWriter gif(path, kW, kH, 8.0);  // 100 / 8 = 12.5 -> 13 cs
    EXPECT_EQ(gif.delayCentiseconds(), 13);
    for (const Image& f : frames) gif.add(f);
    EXPECT_EQ(gif.framesWritten(), 3);
  }
  const DecodedGif g = parseGif(slurp(path));
  EXPECT_EQ(g.width, kW);
  EXPECT_EQ(g.height, kH);
  EXPECT_TRUE(g.loops);
  ASSERT_EQ(g.frames.size(), 3u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const DecodedFrame& f = g.frames[k];
    EXPECT_EQ(f.delay, 13);
    EXPECT_EQ(f.width, kW);
    EXPECT_EQ(f.height, kH);
    ASSERT_EQ(f.indices.size(), static_cast<std::size_t>(kW) * kH);
    int mismatches = 0;
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const std::size_t i = f.indices[static_cast<std::size_t>(y) * kW + x];
        const Rgb got{g.palette[3 * i], g.palette[3 * i + 1], g.palette[3 * i + 2]};
        if (!(got == quantized(frames[k].at(x, y)))) ++mismatches;
      }
    }
    EXPECT_EQ(mismatches, 0) << "frame " << k;
  }
}

TEST(GifWriter, LargeFrameFillsTheLzwTableAndStillDecodes) {
  // A 640 x 480 noisy frame needs far more than 4096 codes: the clear-and-restart path is used.
  test::ScratchDir dir("gif_big");
  const auto path = dir.path() / "big.gif";
  const Image frame = testFrame(640, 480, 5);
  {
    GifWriter gif(path, 640, 480, 30.0);  // 3.33 -> 3 cs
    gif.add(frame);
  }
  const DecodedGif g = parseGif(slurp(path));
  ASSERT_EQ(g.frames.size(), 1u);
  EXPECT_EQ(g.frames[0].delay, 3);
  ASSERT_EQ(g.frames[0].indices.size(), 640u * 480u);
  const std::size_t i = g.frames[0].indices[479u * 640u + 639u];
  EXPECT_EQ((Rgb{g.palette[3 * i], g.palette[3 * i + 1], g.palette[3 * i + 2]}), quantized(frame.at(639, 479)));
}

TEST(GifWriter, DownscalesWideFramesAndIsByteIdenticalForIdenticalFrames) {
  test::ScratchDir dir("gif_scale");
  const Image frame = testFrame(1280, 720, 7);
  for (const char* name : {"a.gif", "b.gif"}) {
    GifWriter gif(dir.path() / name, 1280, 720, 10.0);
    EXPECT_EQ(gif.gifWidth(), 640);
    EXPECT_EQ(gif.gifHeight(), 360);
    gif.add(frame);
    gif.add(frame);
  }
  const std::string a = slurp(dir.path() / "a.gif"), b = slurp(dir.path() / "b.gif");
  EXPECT_EQ(a, b);
  const DecodedGif g = parseGif(a);
  EXPECT_EQ(g.width, 640);
  EXPECT_EQ(g.height, 360);
  ASSERT_EQ(g.frames.size(), 2u);
  EXPECT_EQ(g.frames[0].delay, 10);
  EXPECT_EQ(g.frames[0].indices, g.frames[1].indices);
}

TEST(GifWriter, NoFrameLeavesNoFileAndBadArgumentsThrow) {
  test::ScratchDir dir("gif_bad");
  const auto path = dir.path() / "empty.gif";
  { GifWriter gif(path, 64, 64, 10.0); }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_THROW(GifWriter(dir.path() / "missing" / "x.gif", 64, 64, 10.0), RenderError);
  EXPECT_THROW(GifWriter(path, 0, 64, 10.0), RenderError);
  EXPECT_THROW(GifWriter(path, 64, 64, 0.0), RenderError);
  GifWriter gif(path, 64, 64, 10.0);
  EXPECT_THROW(gif.add(testFrame(32, 64, 1)), RenderError);
}

}  // namespace
}  // namespace rolab::render
