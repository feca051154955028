//! Image types: the detector's input and the renderers' output, in memory.
//!
//! **Pixel convention** (OpenCV's): pixel (x, y) is the sample at the *centre* of the pixel, so
//! integer coordinates are pixel centres; x right, y down; rows are stored top row first.
//! Reading files into these types is [`crate::formats::image`]'s job.

/// Largest image the readers accept: 100 megapixels (a 30000 × 30000 header is refused before
/// anything is allocated).
pub const MAX_PIXELS: u64 = 100_000_000;

/// An 8-bit gray image, row-major, top row first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Gray8 {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// `width × height` samples.
    pub data: Vec<u8>,
}

impl Gray8 {
    /// An image filled with `value`.
    pub fn filled(width: u32, height: u32, value: u8) -> Gray8 {
        Gray8 {
            width,
            height,
            data: vec![value; width as usize * height as usize],
        }
    }

    /// The image as a borrowed view (what the detector reads).
    #[inline]
    pub fn view(&self) -> GrayRef<'_> {
        GrayRef {
            width: self.width,
            height: self.height,
            data: &self.data,
        }
    }

    /// The sample at (x, y); callers keep x < width and y < height.
    #[inline]
    pub fn at(&self, x: u32, y: u32) -> u8 {
        self.view().at(x, y)
    }

    /// Bilinear interpolation at (x, y) ([`GrayRef::sample`]).
    #[inline]
    pub fn sample(&self, x: f64, y: f64) -> f64 {
        self.view().sample(x, y)
    }

    /// The image with every sample inverted (255 − v).
    pub fn inverted(&self) -> Gray8 {
        self.view().inverted()
    }

    /// PNG bytes (8-bit gray).
    pub fn to_png(&self) -> Vec<u8> {
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, self.width, self.height);
            encoder.set_color(png::ColorType::Grayscale);
            encoder.set_depth(png::BitDepth::Eight);
            // Writing into memory cannot fail for consistent sizes.
            let mut writer = encoder.write_header().expect("png header");
            writer.write_image_data(&self.data).expect("png data");
        }
        bytes
    }
}

/// An 8-bit gray image borrowed from someone else's buffer (a [`Gray8`]'s, or a NumPy
/// array's), row-major, top row first: the detector's input, so that a caller's pixels are
/// read in place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GrayRef<'a> {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// `width × height` samples.
    pub data: &'a [u8],
}

impl<'a> From<&'a Gray8> for GrayRef<'a> {
    fn from(image: &'a Gray8) -> GrayRef<'a> {
        image.view()
    }
}

impl GrayRef<'_> {
    /// The sample at (x, y); callers keep x < width and y < height.
    #[inline]
    pub fn at(&self, x: u32, y: u32) -> u8 {
        self.data[y as usize * self.width as usize + x as usize]
    }

    /// Bilinear interpolation at (x, y) in OpenCV's convention (integer = pixel centre),
    /// clamped to the border.
    #[inline]
    pub fn sample(&self, x: f64, y: f64) -> f64 {
        // Inside the image (the common case): four neighbours that all exist, no clamping.
        let (wf, hf) = (f64::from(self.width), f64::from(self.height));
        if x >= 0.0 && y >= 0.0 && x < wf - 1.0 && y < hf - 1.0 {
            // Through u32, which holds any coordinate here: a float converts to and from it
            // in one instruction each, where usize needs the unsigned 64-bit sequences.
            let (ix, iy) = (x as u32, y as u32);
            let (ax, ay) = (x - f64::from(ix), y - f64::from(iy));
            let w = self.width as usize;
            let at = iy as usize * w + ix as usize;
            // The two rows' pairs as fixed-size arrays: two bounds checks, not four.
            let pair = |i: usize| -> (f64, f64) {
                match self.data.get(i..i + 2) {
                    Some(&[a, b]) => (f64::from(a), f64::from(b)),
                    _ => (0.0, 0.0),
                }
            };
            let ((p00, p01), (p10, p11)) = (pair(at), pair(at + w));
            let top = p00 * (1.0 - ax) + p01 * ax;
            let bottom = p10 * (1.0 - ax) + p11 * ax;
            return top * (1.0 - ay) + bottom * ay;
        }
        self.sample_clamped(x, y)
    }

    /// [`GrayRef::sample`] where a neighbour lies outside the image (kept out of line, so that
    /// the common case inlines into the sampling loops).
    #[cold]
    #[inline(never)]
    fn sample_clamped(&self, x: f64, y: f64) -> f64 {
        let (w, h) = (self.width as i64, self.height as i64);
        // floor by truncation and a correction below zero: `f64::floor` is a libm call on the
        // baseline x86-64 target, and this is the detector's innermost sampling.
        let floor = |v: f64| {
            let t = v as i64;
            if (t as f64) > v {
                t.saturating_sub(1)
            } else {
                t
            }
        };
        let (fx, fy) = (floor(x), floor(y));
        let (ax, ay) = (x - fx as f64, y - fy as f64);
        let x0 = fx.clamp(0, w - 1) as usize;
        let y0 = fy.clamp(0, h - 1) as usize;
        let x1 = (fx + 1).clamp(0, w - 1) as usize;
        let y1 = (fy + 1).clamp(0, h - 1) as usize;
        let w = self.width as usize;
        let p = |xx: usize, yy: usize| f64::from(self.data[yy * w + xx]);
        let top = p(x0, y0) * (1.0 - ax) + p(x1, y0) * ax;
        let bottom = p(x0, y1) * (1.0 - ax) + p(x1, y1) * ax;
        top * (1.0 - ay) + bottom * ay
    }

    /// The image with every sample inverted (255 − v).
    pub fn inverted(&self) -> Gray8 {
        Gray8 {
            width: self.width,
            height: self.height,
            data: self.data.iter().map(|v| 255 - v).collect(),
        }
    }

    /// An owned copy.
    pub fn to_gray8(&self) -> Gray8 {
        Gray8 {
            width: self.width,
            height: self.height,
            data: self.data.to_vec(),
        }
    }
}

/// An 8-bit RGB image, row-major, top row first, 3 samples (red, green, blue) per pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rgb8 {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// `3 × width × height` samples.
    pub data: Vec<u8>,
}

impl Rgb8 {
    /// PNG bytes (8-bit RGB).
    pub fn to_png(&self) -> Vec<u8> {
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, self.width, self.height);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            // Writing into memory cannot fail for consistent sizes.
            let mut writer = encoder.write_header().expect("png header");
            writer.write_image_data(&self.data).expect("png data");
        }
        bytes
    }
}

/// A 16-bit gray image (thermal radiometric output), row-major, top row first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Gray16 {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// `width × height` samples.
    pub data: Vec<u16>,
}

impl Gray16 {
    /// PNG bytes (16-bit gray, big-endian as PNG stores it).
    pub fn to_png(&self) -> Vec<u8> {
        let bytes: Vec<u8> = self.data.iter().flat_map(|v| v.to_be_bytes()).collect();
        let mut out = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
            encoder.set_color(png::ColorType::Grayscale);
            encoder.set_depth(png::BitDepth::Sixteen);
            // Writing into memory cannot fail for consistent sizes.
            let mut writer = encoder.write_header().expect("png header");
            writer.write_image_data(&bytes).expect("png data");
        }
        out
    }
}

/// A sample type [`gaussian_blur`] works on (`f32` for the detectors, `f64` for the
/// renderers).
pub(crate) trait BlurSample:
    Copy + Default + std::ops::Add<Output = Self> + std::ops::Mul<Output = Self>
{
    /// The kernel weight as this type.
    fn weight(w: f64) -> Self;
}

impl BlurSample for f32 {
    fn weight(w: f64) -> f32 {
        w as f32
    }
}

impl BlurSample for f64 {
    fn weight(w: f64) -> f64 {
        w
    }
}

/// Separable Gaussian blur of a row-major `width` × `height` image in place: standard
/// deviation `sigma` px, kernel radius ⌈`reach`·σ⌉, borders replicated; σ ≤ 0 (or NaN)
/// leaves it unchanged. Rows, then columns; each output sums its taps in kernel order.
pub(crate) fn gaussian_blur<T: BlurSample>(
    values: &mut [T],
    width: usize,
    height: usize,
    sigma: f64,
    reach: f64,
) {
    if sigma.is_nan() || sigma <= 0.0 || width == 0 || height == 0 {
        return;
    }
    let radius = (reach * sigma).ceil() as usize;
    let weights: Vec<f64> = (0..=2 * radius)
        .map(|k| {
            let d = k as f64 - radius as f64;
            (-(d * d) / (2.0 * sigma * sigma)).exp()
        })
        .collect();
    let total: f64 = weights.iter().sum();
    let kernel: Vec<T> = weights.iter().map(|w| T::weight(w / total)).collect();
    // One line at a time, padded with its end samples so the taps need no bounds.
    let mut padded: Vec<T> = Vec::new();
    let mut pass = |count: usize, len: usize, at: &dyn Fn(usize, usize) -> usize| {
        for n in 0..count {
            padded.clear();
            padded.extend(std::iter::repeat_n(values[at(n, 0)], radius));
            padded.extend((0..len).map(|i| values[at(n, i)]));
            padded.extend(std::iter::repeat_n(values[at(n, len - 1)], radius));
            for (i, taps) in padded.windows(2 * radius + 1).enumerate() {
                let mut s = T::default();
                for (&k, &v) in kernel.iter().zip(taps) {
                    s = s + k * v;
                }
                values[at(n, i)] = s;
            }
        }
    };
    pass(height, width, &|row, i| row * width + i);
    pass(width, height, &|col, i| i * width + col);
}
