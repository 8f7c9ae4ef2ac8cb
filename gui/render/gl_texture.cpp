// GlTexture: format mapping and banded uploads (see gl_texture.hpp).
#include "gl_texture.hpp"

#include <algorithm>
#include <utility>

namespace studio {
namespace {

struct Format {
  GLint internal;
  GLenum format, type;
  GLint swizzle[4];
};

// Grey images are expanded by swizzling, not by copying pixels on the UI thread.
Format format_of(const retarget::Image& img) {
  using retarget::SampleType;
  static constexpr GLenum kFormats[] = {GL_RED, GL_RG, GL_RGB, GL_RGBA};
  const int c = img.channels();
  Format f{};
  f.format = kFormats[c - 1];
  switch (img.type()) {
    case SampleType::u8: {
      static constexpr GLint k[] = {GL_R8, GL_RG8, GL_RGB8, GL_RGBA8};
      f.internal = k[c - 1];
      f.type = GL_UNSIGNED_BYTE;
      break;
    }
    case SampleType::u16: {
      static constexpr GLint k[] = {GL_R16, GL_RG16, GL_RGB16, GL_RGBA16};
      f.internal = k[c - 1];
      f.type = GL_UNSIGNED_SHORT;
      break;
    }
    case SampleType::f32: {
      static constexpr GLint k[] = {GL_R16F, GL_RG16F, GL_RGB16F, GL_RGBA16F};
      f.internal = k[c - 1];
      f.type = GL_FLOAT;
      break;
    }
  }
  const GLint grey[4] = {GL_RED, GL_RED, GL_RED, GL_ONE};
  const GLint grey_alpha[4] = {GL_RED, GL_RED, GL_RED, GL_GREEN};
  const GLint rgb[4] = {GL_RED, GL_GREEN, GL_BLUE, GL_ONE};
  const GLint rgba[4] = {GL_RED, GL_GREEN, GL_BLUE, GL_ALPHA};
  const GLint* s = c == 1 ? grey : c == 2 ? grey_alpha : c == 3 ? rgb : rgba;
  std::copy(s, s + 4, f.swizzle);
  return f;
}

}  // namespace

GlTexture::~GlTexture() {
  release(front_);
  release(back_);
}

void GlTexture::release(Tex& t) {
  if (t.id) glDeleteTextures(1, &t.id);
  t = {};
}

void GlTexture::set(std::shared_ptr<const retarget::Image> image, bool mipmaps) {
  if (image == src_) return;
  src_ = std::move(image);
  rows_done_ = 0;
  uploaded_ = false;
  mipmaps_ = mipmaps;
  if (!src_ || src_->empty()) {
    src_.reset();
    cleared_ = true;
    return;
  }
  const Format f = format_of(*src_);
  if (back_.id == 0 || back_.w != src_->width() || back_.h != src_->height() ||
      back_.internal != f.internal || back_.mipmaps != mipmaps) {
    release(back_);
    glGenTextures(1, &back_.id);
    back_.w = src_->width();
    back_.h = src_->height();
    back_.internal = f.internal;
    back_.mipmaps = mipmaps;
    glBindTexture(GL_TEXTURE_2D, back_.id);
    glTexImage2D(GL_TEXTURE_2D, 0, f.internal, back_.w, back_.h, 0, f.format, f.type, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
  }
  glBindTexture(GL_TEXTURE_2D, back_.id);
  glTexParameteriv(GL_TEXTURE_2D, GL_TEXTURE_SWIZZLE_RGBA, f.swizzle);
}

std::size_t GlTexture::upload_step(std::size_t budget) {
  if (!pending()) return 0;
  const Format f = format_of(*src_);
  const std::size_t row_bytes = src_->stride();
  const int rows =
      static_cast<int>(std::clamp<std::size_t>(budget / std::max<std::size_t>(1, row_bytes), 1,
                                               static_cast<std::size_t>(src_->height() - rows_done_)));
  glBindTexture(GL_TEXTURE_2D, back_.id);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexSubImage2D(GL_TEXTURE_2D, 0, 0, rows_done_, src_->width(), rows, f.format, f.type,
                  src_->row<std::byte>(rows_done_));
  rows_done_ += rows;
  if (rows_done_ == src_->height()) {
    if (mipmaps_) {
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 1000);
      glGenerateMipmap(GL_TEXTURE_2D);
    }
    std::swap(front_, back_);
    uploaded_ = true;
    cleared_ = false;
  }
  return row_bytes * rows;
}

void GlTexture::bind(int unit, float texel_scale) const {
  glActiveTexture(GL_TEXTURE0 + unit);
  glBindTexture(GL_TEXTURE_2D, front_.id);
  if (!front_.id) return;
  const bool nearest = texel_scale > 1.0f;
  const bool mip = front_.mipmaps && texel_scale < 0.99f;
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, nearest ? GL_NEAREST : GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER,
                  mip       ? GL_LINEAR_MIPMAP_LINEAR
                  : nearest ? GL_NEAREST
                            : GL_LINEAR);
}

}  // namespace studio
