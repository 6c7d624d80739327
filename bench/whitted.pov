// POV-Ray 3.7 equivalent of lumos's built-in `whitted` scene (scenes/whitted.json), for the
// side-by-side benchmark in bench/run.py. POV-Ray is left-handed, so z is negated; the work
// matches (same objects, lights, recursion depth, resolution and samples per pixel), the exact
// lighting needn't. Recursion stops alike: max_trace_level 6 (POV-Ray counts the camera ray as
// level 1) is lumos's max_depth 5, and adc_bailout 0.0001 is lumos's cut of branches whose
// weight falls below 1e-4 (POV-Ray's default, 1/255, would trace fewer rays than lumos does).
#version 3.7;
global_settings { max_trace_level 6 adc_bailout 0.0001 assumed_gamma 1.0 ambient_light rgb 0.15 }
background { rgb <0.35, 0.55, 0.9> }
camera {
  perspective
  location <0, 1.6, -6.5>
  look_at <0, 0.9, 0>
  right x * 4/3
  angle 51.77   // horizontal: 2·atan(tan(20°)·4/3), for lumos's 40° vertical fov
}
light_source { <4, 6, -5> color rgb 55 fade_distance 1 fade_power 2 }
light_source { <-5, 5, -3> color rgb 15 fade_distance 1 fade_power 2 }
// Checkerboard floor, 20×20 units, 1-unit squares.
box {
  <-10, -0.01, -10>, <10, 0, 10>
  pigment { checker rgb <0.9, 0.1, 0.05>, rgb <0.95, 0.85, 0.1> }
  finish { ambient 1 diffuse 1 }
}
// Mirror sphere.
sphere {
  <-0.9, 1.2, 1.4>, 1.0
  pigment { rgb 0.05 }
  finish { ambient 0.05 diffuse 1 phong 0.6 phong_size 80 reflection { 0.85 } }
}
// Glass sphere: Fresnel reflection and refraction.
sphere {
  <0.75, 1.0, -0.9>, 0.75
  pigment { rgbf <1, 1, 1, 1> }
  finish { ambient 0 diffuse 0 reflection { 0, 1 fresnel on } conserve_energy }
  interior { ior 1.5 }
}
