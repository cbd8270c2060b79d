#include "levelscan/core/bit_image.hpp"

#include <gtest/gtest.h>

#include <deque>
#include <random>
#include <vector>

namespace levelscan {
namespace {

using Dense = std::vector<std::vector<int>>;

Dense random_dense(std::mt19937& rng, std::uint32_t w, std::uint32_t h, double fill) {
  std::bernoulli_distribution on(fill);
  Dense d(h, std::vector<int>(w, 0));
  for (auto& row : d) {
    for (auto& v : row) v = on(rng) ? 1 : 0;
  }
  return d;
}

Dense naive_morph(const Dense& in, int r, bool dil) {
  const int h = static_cast<int>(in.size()), w = static_cast<int>(in[0].size());
  Dense out(in.size(), std::vector<int>(in[0].size(), 0));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      bool any = false, all = true;
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const int xx = x + dx, yy = y + dy;
          const bool v = xx >= 0 && yy >= 0 && xx < w && yy < h &&
                         in[static_cast<std::size_t>(yy)][static_cast<std::size_t>(xx)];
          any = any || v;
          all = all && v;
        }
      }
      out[static_cast<std::size_t>(y)][static_cast<std::size_t>(x)] = (dil ? any : all) ? 1 : 0;
    }
  }
  return out;
}

struct Img {
  std::vector<std::uint64_t> words;
  BitImage img;
  Img(std::uint32_t w, std::uint32_t h) : words(BitImage::words_for(w, h)), img(words.data(), w, h) {}
};

void load(const Dense& d, const BitImage& img) {
  img.clear();
  for (std::uint32_t y = 0; y < img.height(); ++y) {
    for (std::uint32_t x = 0; x < img.width(); ++x) {
      if (d[y][x]) img.set(x, y);
    }
  }
}

Dense store(const BitImage& img) {
  Dense d(img.height(), std::vector<int>(img.width(), 0));
  for (std::uint32_t y = 0; y < img.height(); ++y) {
    for (std::uint32_t x = 0; x < img.width(); ++x) d[y][x] = img.get(x, y) ? 1 : 0;
  }
  return d;
}

TEST(BitImage, SetResetAndSpansTouchOnlyTheirPixels) {
  std::mt19937 rng(7);
  for (std::uint32_t w : {1u, 63u, 64u, 65u, 130u}) {
    Img a(w, 3);
    Dense want = random_dense(rng, w, 3, 0.5);
    load(want, a.img);
    std::uniform_int_distribution<std::uint32_t> px(0, w - 1), row(0, 2);
    for (int i = 0; i < 200; ++i) {
      const std::uint32_t x = px(rng), y = row(rng);
      if (i % 3 == 0) {
        a.img.reset(x, y);
        want[y][x] = 0;
      } else if (i % 3 == 1) {
        a.img.set(x, y);
        want[y][x] = 1;
      } else {
        const std::uint32_t x1 = std::max(x, px(rng));
        a.img.set_span(x, x1, y);
        for (std::uint32_t j = x; j <= x1; ++j) want[y][j] = 1;
      }
      ASSERT_EQ(store(a.img), want) << "width " << w << " step " << i;
    }
    EXPECT_EQ(a.img.row(0)[a.img.stride() - 1] & ~a.img.last_word_mask(), 0u);
  }
}

TEST(BitImage, MorphologyMatchesNaiveOnRandomImages) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 80; ++trial) {
    const auto w = static_cast<std::uint32_t>(1 + rng() % 200), h = static_cast<std::uint32_t>(1 + rng() % 40);
    const int r = static_cast<int>(rng() % 5);
    const Dense d = random_dense(rng, w, h, 0.1 + 0.8 * (trial % 5) / 5.0);
    for (bool dil : {true, false}) {
      Img in(w, h), out(w, h);
      load(d, in.img);
      if (dil) dilate(in.img, out.img, r); else erode(in.img, out.img, r);
      ASSERT_EQ(store(out.img), naive_morph(d, r, dil)) << "trial " << trial << " w " << w << " r " << r;
    }
    Img a(w, h), scratch(w, h);
    load(d, a.img);
    close_image(a.img, scratch.img, r);
    open_image(a.img, scratch.img, r);
    Dense ref = d;
    if (r > 0) ref = naive_morph(naive_morph(naive_morph(naive_morph(d, r, true), r, false), r, false), r, true);
    ASSERT_EQ(store(a.img), ref) << "trial " << trial;
  }
}

TEST(BitImage, CloseOpenMatchesNaiveOnRandomImages) {
  std::mt19937 rng(6);
  for (int trial = 0; trial < 120; ++trial) {
    const auto w = static_cast<std::uint32_t>(1 + rng() % 200), h = static_cast<std::uint32_t>(1 + rng() % 40);
    const int c = static_cast<int>(rng() % 3), o = static_cast<int>(rng() % 3);
    const Dense d = random_dense(rng, w, h, 0.1 + 0.8 * (trial % 5) / 5.0);
    Img a(w, h), scratch(w, h);
    load(d, a.img);
    close_open_image(a.img, scratch.img, c, o);
    Dense ref = d;
    if (c > 0) ref = naive_morph(naive_morph(ref, c, true), c, false);
    if (o > 0) ref = naive_morph(naive_morph(ref, o, false), o, true);
    ASSERT_EQ(store(a.img), ref) << "trial " << trial << " w " << w << " h " << h << " close " << c << " open " << o;
  }
}

TEST(BitImage, LabellingMatchesBfsOnRandomImages) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 100; ++trial) {
    // Every 10th image fills its last word (runs reaching the row's end).
    const auto w = trial % 10 == 0 ? 64u * static_cast<std::uint32_t>(1 + trial % 3) : static_cast<std::uint32_t>(1 + rng() % 150);
    const auto h = static_cast<std::uint32_t>(1 + rng() % 50);
    const Dense d = random_dense(rng, w, h, 0.2 + 0.6 * (trial % 4) / 4.0);
    Img im(w, h);
    load(d, im.img);
    std::vector<levelscan::Run> runs(w * h);
    std::vector<std::uint32_t> parent(w * h), rows(h + 1);
    std::vector<ComponentShape> shapes(w * h);
    Labelling lab;
    ASSERT_EQ(label_components(im.img, Span<levelscan::Run>(runs), Span<std::uint32_t>(parent),
                               Span<std::uint32_t>(rows), Span<ComponentShape>(shapes), lab),
              Status::kOk);
    // BFS reference with raster-order labels.
    std::vector<int> ref(w * h, -1);
    int nc = 0;
    std::vector<std::uint32_t> pix, edges;
    for (std::uint32_t y = 0; y < h; ++y) {
      for (std::uint32_t x = 0; x < w; ++x) {
        if (!d[y][x] || ref[y * w + x] >= 0) continue;
        std::deque<std::pair<int, int>> q{{static_cast<int>(x), static_cast<int>(y)}};
        ref[y * w + x] = nc;
        std::uint32_t np = 0, ne = 0;
        while (!q.empty()) {
          auto [cx, cy] = q.front();
          q.pop_front();
          ++np;
          const int n4[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
          for (auto& o : n4) {
            const int xx = cx + o[0], yy = cy + o[1];
            if (xx < 0 || yy < 0 || xx >= static_cast<int>(w) || yy >= static_cast<int>(h) ||
                !d[static_cast<std::size_t>(yy)][static_cast<std::size_t>(xx)]) {
              ++ne;
            }
          }
          for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
              const int xx = cx + dx, yy = cy + dy;
              if (xx < 0 || yy < 0 || xx >= static_cast<int>(w) || yy >= static_cast<int>(h)) continue;
              const auto ux = static_cast<std::uint32_t>(xx), uy = static_cast<std::uint32_t>(yy);
              if (!d[uy][ux] || ref[uy * w + ux] >= 0) continue;
              ref[uy * w + ux] = nc;
              q.emplace_back(xx, yy);
            }
          }
        }
        pix.push_back(np);
        edges.push_back(ne);
        ++nc;
      }
    }
    ASSERT_EQ(lab.components, static_cast<std::uint32_t>(nc)) << "trial " << trial;
    for (std::uint32_t y = 0; y < h; ++y) {
      for (std::uint32_t x = 0; x < w; ++x) {
        ASSERT_EQ(component_at(Span<const levelscan::Run>(runs.data(), lab.runs), Span<const std::uint32_t>(rows.data(), h + 1), x, y),
                  ref[y * w + x]);
      }
    }
    for (int c = 0; c < nc; ++c) {
      EXPECT_EQ(shapes[static_cast<std::size_t>(c)].pixels, pix[static_cast<std::size_t>(c)]);
      EXPECT_EQ(shapes[static_cast<std::size_t>(c)].boundary_edges, edges[static_cast<std::size_t>(c)]);
    }
  }
}

TEST(BitImage, LabellingReportsTooManyRuns) {
  Img im(64, 4);
  for (std::uint32_t x = 0; x < 64; x += 2) im.img.set(x, 0);  // 32 runs
  std::vector<levelscan::Run> runs(8);
  std::vector<std::uint32_t> parent(8), rows(5);
  std::vector<ComponentShape> shapes(8);
  Labelling lab;
  EXPECT_EQ(label_components(im.img, Span<levelscan::Run>(runs), Span<std::uint32_t>(parent),
                             Span<std::uint32_t>(rows), Span<ComponentShape>(shapes), lab),
            Status::kResourceExhausted);
}

// Reference: flood each 8-connected background part; fill it when it touches no edge and is
// small enough.
Dense naive_fill_holes(const Dense& in, std::size_t max_pixels) {
  const int h = static_cast<int>(in.size()), w = static_cast<int>(in[0].size());
  Dense out = in;
  std::vector<int> seen(static_cast<std::size_t>(w * h), 0);
  for (int y0 = 0; y0 < h; ++y0) {
    for (int x0 = 0; x0 < w; ++x0) {
      if (in[static_cast<std::size_t>(y0)][static_cast<std::size_t>(x0)] || seen[static_cast<std::size_t>(y0 * w + x0)]) continue;
      std::vector<std::pair<int, int>> part{{x0, y0}};
      seen[static_cast<std::size_t>(y0 * w + x0)] = 1;
      bool edge = false;
      for (std::size_t k = 0; k < part.size(); ++k) {
        const auto [cx, cy] = part[k];
        edge = edge || cx == 0 || cy == 0 || cx == w - 1 || cy == h - 1;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = cx + dx, yy = cy + dy;
            if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
            const auto i = static_cast<std::size_t>(yy * w + xx);
            if (in[static_cast<std::size_t>(yy)][static_cast<std::size_t>(xx)] || seen[i]) continue;
            seen[i] = 1;
            part.emplace_back(xx, yy);
          }
        }
      }
      if (edge || part.size() > max_pixels) continue;
      for (const auto& [px, py] : part) out[static_cast<std::size_t>(py)][static_cast<std::size_t>(px)] = 1;
    }
  }
  return out;
}

TEST(BitImage, HoleFillingMatchesFloodFillOnRandomImages) {
  std::mt19937 rng(23);
  for (int trial = 0; trial < 200; ++trial) {
    const auto w = trial % 10 == 0 ? 64u * static_cast<std::uint32_t>(1 + trial % 3) : static_cast<std::uint32_t>(1 + rng() % 140);
    const auto h = static_cast<std::uint32_t>(1 + rng() % 40);
    const Dense d = random_dense(rng, w, h, 0.5 + 0.45 * (trial % 5) / 4.0);
    const std::size_t max_pixels = static_cast<std::size_t>(trial % 7) * 3;
    Img im(w, h), inv(w, h);
    load(d, im.img);
    std::vector<levelscan::Run> runs(w * h);
    std::vector<std::uint32_t> parent(w * h), rows(h + 1);
    std::vector<ComponentShape> shapes(w * h);
    ASSERT_EQ(fill_enclosed_holes(im.img, inv.img, static_cast<double>(max_pixels), Span<levelscan::Run>(runs),
                                  Span<std::uint32_t>(parent), Span<std::uint32_t>(rows),
                                  Span<ComponentShape>(shapes)),
              Status::kOk);
    ASSERT_EQ(store(im.img), naive_fill_holes(d, max_pixels)) << "trial " << trial;
  }
}

TEST(BitImage, HoleFillingTooFragmentedLeavesTheImage) {
  Img im(64, 5), inv(64, 5);
  for (std::uint32_t y = 0; y < 5; ++y) {
    for (std::uint32_t x = y % 2; x < 64; x += 2) im.img.set(x, y);  // a checkerboard: 160 holes
  }
  const Dense before = store(im.img);
  std::vector<levelscan::Run> runs(16);
  std::vector<std::uint32_t> parent(16), rows(6);
  std::vector<ComponentShape> shapes(16);
  EXPECT_EQ(fill_enclosed_holes(im.img, inv.img, 1e9, Span<levelscan::Run>(runs), Span<std::uint32_t>(parent),
                                Span<std::uint32_t>(rows), Span<ComponentShape>(shapes)),
            Status::kResourceExhausted);
  EXPECT_EQ(store(im.img), before);
}

}  // namespace
}  // namespace levelscan
