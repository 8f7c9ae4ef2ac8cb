// CanvasPanel (see canvas_panel.hpp).
#include "canvas_panel.hpp"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace studio {
namespace {

ImU32 tool_colour(retarget::StrokeTool t, float alpha) {
  const int a = static_cast<int>(alpha * 255);
  switch (t) {
    case retarget::StrokeTool::tmask_add: return IM_COL32(255, 140, 25, a);
    case retarget::StrokeTool::tmask_remove: return IM_COL32(50, 140, 255, a);
    case retarget::StrokeTool::protect: return IM_COL32(40, 230, 80, a);
    case retarget::StrokeTool::discard: return IM_COL32(255, 40, 50, a);
  }
  return IM_COL32(255, 255, 255, a);
}

void label(ImDrawList* dl, ImVec2 pos, const char* text) {
  const ImVec2 size = ImGui::CalcTextSize(text);
  dl->AddRectFilled(ImVec2(pos.x - 6, pos.y - 3), ImVec2(pos.x + size.x + 6, pos.y + size.y + 3),
                    IM_COL32(0, 0, 0, 170), 4.0f);
  dl->AddText(pos, IM_COL32(240, 240, 240, 255), text);
}

}  // namespace

void CanvasPanel::draw_stroke(const retarget::Stroke& s, const ViewTransform& view, float ox,
                              float oy) const {
  // A stroke as ImGui shapes, until the overlay texture shows it.
  ImDrawList* dl = ImGui::GetWindowDrawList();
  auto to_screen = [&](const retarget::StrokePoint& p) {
    const Vec2 c = view.to_canvas({p.x + 0.5f, p.y + 0.5f});
    return ImVec2(ox + c.x, oy + c.y);
  };
  const float r = s.radius * view.zoom();
  const ImU32 col = tool_colour(s.tool, 0.35f);
  // One polyline (its segments do not overlap, so the tint is even) with round caps.
  std::vector<ImVec2> pts;
  pts.reserve(s.points.size());
  for (const auto& p : s.points) pts.push_back(to_screen(p));
  if (pts.empty()) return;
  if (pts.size() > 1) dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), col, ImDrawFlags_None, 2 * r);
  dl->AddCircleFilled(pts.front(), r, col, 32);
  if (pts.size() > 1) dl->AddCircleFilled(pts.back(), r, col, 32);
}

CanvasInfo CanvasPanel::draw(const Rect& area, const CanvasGeometry& g, EditorState& editor,
                             CommandQueue& out, std::span<const Vec2> trail) {
  CanvasInfo info;
  ImGui::SetNextWindowPos(ImVec2(area.x, area.y));
  ImGui::SetNextWindowSize(ImVec2(area.w, area.h));
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(0, 0));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoBackground |
                                 ImGuiWindowFlags_NoBringToFrontOnFocus | ImGuiWindowFlags_NoSavedSettings |
                                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoScrollWithMouse |
                                 ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoFocusOnAppearing;
  ImGui::Begin("##canvas", nullptr, flags);
  ImGui::PopStyleVar();
  ImGui::InvisibleButton("##canvas_input", ImVec2(std::max(1.0f, area.w), std::max(1.0f, area.h)),
                         ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonMiddle);
  const ImGuiIO& io = ImGui::GetIO();
  const bool hovered = ImGui::IsItemHovered();
  const Vec2 local{io.MousePos.x - area.x, io.MousePos.y - area.y};
  ViewTransform& view = editor.transform;
  const Vec2 world = view.to_world(local);
  info.hovered = hovered || drag_ != Drag::none;
  info.cursor_world = world;
  const bool space = ImGui::IsKeyDown(GLFW_KEY_SPACE) && !io.WantTextInput;
  // Pixel centres are at integer photo coordinates in strokes (retarget::StrokePoint), while the
  // texture puts pixel i's centre at world i + 0.5.
  const float px = world.x - 0.5f, py = world.y - 0.5f;
  const float divider_x = g.compare.x + editor.split * g.compare.w;

  if (hovered && io.MouseWheel != 0.0f) view.zoom_at(local, std::pow(1.2f, io.MouseWheel));

  if (drag_ == Drag::none && hovered) {
    if (ImGui::IsMouseClicked(ImGuiMouseButton_Middle)) {
      drag_ = Drag::pan;
      drag_button_ = ImGuiMouseButton_Middle;
    } else if (ImGui::IsMouseClicked(ImGuiMouseButton_Left)) {
      drag_button_ = ImGuiMouseButton_Left;
      if (space)
        drag_ = Drag::pan;
      else if (g.split)
        drag_ = Drag::divider;  // grab it anywhere: the divider jumps to the cursor
      else if (g.can_paint) {
        drag_ = Drag::paint;
        stroke_.begin(editor.brush.tool, editor.brush.radius, editor.brush.hardness, px, py);
      }
    }
  }
  switch (drag_) {
    case Drag::pan:
      view.pan({io.MouseDelta.x, io.MouseDelta.y});
      editor.fit_pending = false;
      break;
    case Drag::divider:
      if (g.compare.w > 0) editor.split = std::clamp((world.x - g.compare.x) / g.compare.w, 0.0f, 1.0f);
      break;
    case Drag::paint:
      for (const Vec2& p : trail) {
        const Vec2 w = view.to_world({p.x - area.x, p.y - area.y});
        stroke_.add(w.x - 0.5f, w.y - 0.5f);
      }
      stroke_.add(px, py);
      break;
    case Drag::none: break;
  }
  if (drag_ != Drag::none && !ImGui::IsMouseDown(drag_button_)) {
    if (drag_ == Drag::paint)
      if (auto s = stroke_.finish(px, py)) post(out, CommitStroke{std::move(*s)});
    drag_ = Drag::none;
  }

  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 origin(area.x, area.y);
  auto to_screen = [&](float wx, float wy) {
    const Vec2 c = view.to_canvas({wx, wy});
    return ImVec2(origin.x + c.x, origin.y + c.y);
  };
  dl->PushClipRect(origin, ImVec2(area.x + area.w, area.y + area.h), true);
  for (const retarget::Stroke& s : g.pending) draw_stroke(s, view, area.x, area.y);
  if (drag_ == Drag::paint && stroke_.active()) draw_stroke(stroke_.current(), view, area.x, area.y);
  if (g.split) {
    const ImVec2 top = to_screen(divider_x, g.compare.y);
    const float cy = area.y + area.h / 2;
    dl->AddCircleFilled(ImVec2(top.x, cy), 14, IM_COL32(240, 240, 240, 230), 24);
    dl->AddTriangleFilled(ImVec2(top.x - 10, cy), ImVec2(top.x - 3, cy - 6), ImVec2(top.x - 3, cy + 6),
                          IM_COL32(30, 30, 30, 255));
    dl->AddTriangleFilled(ImVec2(top.x + 10, cy), ImVec2(top.x + 3, cy - 6), ImVec2(top.x + 3, cy + 6),
                          IM_COL32(30, 30, 30, 255));
    label(dl, ImVec2(std::max(area.x + 8, top.x - 70), area.y + 10), "before");
    label(dl, ImVec2(std::min(area.x + area.w - 50, top.x + 16), area.y + 10), "after");
  }
  if (!g.badge.empty()) label(dl, ImVec2(area.x + 12, area.y + area.h - 30), g.badge.c_str());
  if (!g.resolution.empty()) {
    const float width = ImGui::CalcTextSize(g.resolution.c_str()).x;
    label(dl, ImVec2(area.x + area.w - width - 16, area.y + area.h - 30), g.resolution.c_str());
  }
  if (!g.hint.empty()) {
    const ImVec2 size = ImGui::CalcTextSize(g.hint.c_str());
    label(dl, ImVec2(area.x + (area.w - size.x) / 2, area.y + (area.h - size.y) / 2), g.hint.c_str());
  }
  dl->PopClipRect();
  ImGui::End();

  info.show_brush = g.can_paint && info.hovered && drag_ != Drag::pan && !space;
  if (hovered && space)
    ImGui::SetMouseCursor(ImGuiMouseCursor_Hand);
  else if (info.show_brush)
    ImGui::SetMouseCursor(ImGuiMouseCursor_None);  // the ring is the cursor
  return info;
}

}  // namespace studio
