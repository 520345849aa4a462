// Silhouettes of every spline kind, ambient-only white on black: the twin
// of splines_silhouettes.toml. `right -x` makes POV-Ray's coordinates
// right-handed, so every number is the same as in the TOML file.
#version 3.7;
global_settings { assumed_gamma 1.0 ambient_light rgb 1 }
background { rgb 0 }
camera { perspective location <0, 1.0, 9> look_at <0, 0.8, 0> right -x*640/360 up y angle 60.02446912750195 }
lathe { bezier_spline 28, <0, 0>, <0.3, 0>, <0.5, 0>, <0.55, 0.03>, <0.55, 0.03>, <0.55, 0.06>, <0.2, 0.08>, <0.1, 0.2>, <0.1, 0.2>, <0.06, 0.35>, <0.06, 0.7>, <0.1, 0.85>, <0.1, 0.85>, <0.5, 0.9>, <0.7, 1.3>, <0.62, 1.9>, <0.62, 1.9>, <0.61, 1.92>, <0.59, 1.92>, <0.58, 1.9>, <0.58, 1.9>, <0.65, 1.35>, <0.45, 1.0>, <0, 0.98>, <0, 0.98>, <0, 0.6>, <0, 0.3>, <0, 0> pigment { rgb 1 } finish { ambient 1 diffuse 0 } rotate <25, 0, 0> translate <-3.0, 0, 0> }
lathe { quadratic_spline 10, <1.55, -0.35>, <1.7, 0>, <1.55, 0.35>, <1.2, 0.5>, <0.85, 0.35>, <0.7, 0>, <0.85, -0.35>, <1.2, -0.5>, <1.55, -0.35>, <1.7, 0> pigment { rgb 1 } finish { ambient 1 diffuse 0 } rotate <60, 0, 0> translate <-0.4, 1.2, 0> }
prism { cubic_spline 0, 0.3, 9, <0.5, -0.6>, <0.8, 0>, <0.4, 0.55>, <-0.3, 0.5>, <-0.75, 0>, <-0.3, -0.5>, <0.5, -0.6>, <0.8, 0>, <0.4, 0.55> pigment { rgb 1 } finish { ambient 1 diffuse 0 } rotate <50, 0, 0> translate <1.8, 1.4, 0> }
prism { quadratic_spline -0.2, 0.2, 6, <0, -1>, <1, 0>, <0, 1>, <-1, 0>, <0, -1>, <1, 0> pigment { rgb 1 } finish { ambient 1 diffuse 0 } rotate <70, 0, 0> rotate <0, 0, 15> translate <1.2, -0.6, 0> }
prism { bezier_spline -0.15, 0.15, 8, <0, 0>, <0.6, -0.4>, <1.0, 0.4>, <1.0, 1.0>, <1.0, 1.0>, <0.4, 1.2>, <-0.2, 0.6>, <0, 0> pigment { rgb 1 } finish { ambient 1 diffuse 0 } rotate <80, 0, 0> translate <3.0, 0.0, 0> }
sor { 8, <0.35, -0.2>, <0.3, 0>, <0.55, 0.35>, <0.62, 0.7>, <0.45, 1.1>, <0.25, 1.35>, <0.3, 1.55>, <0.42, 1.75> open pigment { rgb 1 } finish { ambient 1 diffuse 0 } rotate <30, 0, 0> translate <-1.5, -1.3, 0> }
