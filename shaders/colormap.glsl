// Perceptual colour map for the saliency / significance heat map: a degree-6 least-squares
// polynomial fitted (by us, per channel) to nine samples of matplotlib's viridis at t = 0, 1/8,
// ..., 1; the fit stays within 0.015 of the samples. Viridis is perceptually uniform and stays
// readable for colour-blind viewers and in greyscale, unlike a rainbow map.

vec3 viridis(float t) {
  t = clamp(t, 0.0, 1.0);
  const vec3 c0 = vec3(0.267416, 0.004867, 0.329358);
  const vec3 c1 = vec3(0.728625, 0.274812, 0.522744);
  const vec3 c2 = vec3(-7.993664, 10.669054, 9.403456);
  const vec3 c3 = vec3(31.669068, -40.849134, -57.197992);
  const vec3 c4 = vec3(-72.796385, 68.024151, 130.292325);
  const vec3 c5 = vec3(83.806225, -52.161836, -133.380539);
  const vec3 c6 = vec3(-34.688690, 14.944004, 50.174653);
  return clamp(c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * c6))))), 0.0, 1.0);
}
