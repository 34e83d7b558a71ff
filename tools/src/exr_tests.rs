//! The EXR writer and reader together: round trips, the header we write, and
//! files that claim more than they hold.

#[cfg(test)]
mod tests {
    use crate::exr_header::walk_headers;
    use crate::scratch::scratch;
    use crate::{
        Error, ExrCompression, ExrOptions, ExrSample, ExrStream, ExrValue, Image, SampleType, StreamChannel, write_exr,
    };
    use exr::meta::MetaData;
    use exr::prelude::*;

    fn layered() -> Image {
        let mut image = Image::new(3, 2);
        let ramp: Vec<f32> = (0..6).map(|i| i as f32 * 0.25).collect();
        for name in ["R", "G", "B", "direct.R", "direct.G", "direct.B", "shadow.Y"] {
            image.push_channel(name, SampleType::F16, ramp.clone()).unwrap();
        }
        image.push_channel("N.X", SampleType::F32, vec![-1.0, 0.5, 0.1, 0.2, 0.3, 1e-7]).unwrap();
        image
    }

    #[test]
    fn single_part_round_trip_keeps_names_types_and_values() {
        let (_dir, path) = scratch("layers.exr");
        let original = layered();
        write_exr(&path, &original, &ExrOptions::default()).unwrap();
        let back = crate::load(&path).unwrap();
        assert_eq!(back.parts, 1);
        let mut names = original.channel_names();
        names.sort();
        let mut got = back.channel_names();
        got.sort();
        assert_eq!(got, names);
        for c in &original.channels {
            let b = back.channels.iter().find(|b| b.name == c.name).unwrap();
            assert_eq!(b.sample_type, c.sample_type, "{}", c.name);
            assert_eq!(b.data, c.data, "{}", c.name);
        }
    }

    #[test]
    fn writes_zip16_scanlines_increasing() {
        let (_dir, path) = scratch("enc.exr");
        write_exr(&path, &layered(), &ExrOptions::default()).unwrap();
        let meta = MetaData::read_from_file(&path, true).unwrap();
        let header = &meta.headers[0];
        assert_eq!(header.compression, Compression::ZIP16);
        assert_eq!(header.blocks, exr::meta::BlockDescription::ScanLines);
        assert_eq!(header.line_order, LineOrder::Increasing);
        assert!(header.shared_attributes.chromaticities.is_some());
    }

    #[test]
    fn every_compression_round_trips_exactly() {
        for compression in [ExrCompression::None, ExrCompression::Rle, ExrCompression::Zips, ExrCompression::Piz] {
            let (_dir, path) = scratch(&format!("{compression:?}.exr"));
            write_exr(&path, &layered(), &ExrOptions { compression, ..ExrOptions::default() }).unwrap();
            let back = crate::load(&path).unwrap();
            for c in &layered().channels {
                assert_eq!(back.channel(&c.name), Some(&c.data[..]), "{compression:?} {}", c.name);
            }
        }
    }

    #[test]
    fn multi_part_round_trip_and_float_option() {
        let (_dir, path) = scratch("parts.exr");
        let options = ExrOptions {
            all_float: true,
            multi_part: true,
            attributes: vec![("imgtool/test".into(), "yes".into()), ("software".into(), "raytracer 0.1".into())],
            compression: ExrCompression::Zip,
            zip_level: crate::ZipLevel::new(6).unwrap(),
        };
        write_exr(&path, &layered(), &options).unwrap();
        let back = crate::load(&path).unwrap();
        assert_eq!(back.parts, 4);
        assert_eq!(back.channel("direct.G"), layered().channel("direct.G"));
        assert!(back.channels.iter().all(|c| c.sample_type == SampleType::F32));
        let has = |key: &str, value: &str| back.attributes.iter().any(|(k, v)| k.ends_with(key) && v == value);
        assert!(has("imgtool/test", "yes"));
        assert!(has("software", "raytracer 0.1"));
    }

    #[test]
    fn same_names_in_later_parts_get_the_part_name() {
        // Multi-part files from other tools often repeat R,G,B in each part.
        let (_dir, path) = scratch("dup.exr");
        let part = |name: &str, v: f32| {
            let list = ["R", "G", "B"].iter().map(|c| AnyChannel::new(*c, FlatSamples::F32(vec![v; 4]))).collect();
            Layer::new(Vec2(2, 2), LayerAttributes::named(name), Encoding::SMALL_LOSSLESS, AnyChannels::sort(list))
        };
        let attrs = ImageAttributes::new(IntegerBounds::from_dimensions(Vec2(2, 2)));
        let file = exr::image::Image::from_layers(attrs, vec![part("beauty", 1.0), part("direct", 0.5)]);
        file.write().to_file(&path).unwrap();
        let back = crate::load(&path).unwrap();
        assert_eq!(back.channel_names(), ["R", "G", "B", "direct.R", "direct.G", "direct.B"]);
        assert_eq!(back.layer("direct").unwrap().channel("G"), Some(&[0.5; 4][..]));
    }

    #[test]
    fn garbage_is_a_decode_error_and_missing_a_read_error() {
        let (_dir, path) = scratch("garbage.exr");
        std::fs::write(&path, b"not an exr at all").unwrap();
        let err = crate::load(&path).unwrap_err();
        assert!(err.is_unreadable_input(), "{err:?}");
        let (_dir, missing) = scratch("missing.exr");
        let err = crate::load(&missing).unwrap_err();
        assert!(matches!(err, Error::Read { .. }), "{err:?}");
    }

    fn names_in_header(path: &std::path::Path) -> Vec<Vec<String>> {
        let bytes = std::fs::read(path).unwrap();
        let (headers, _) = walk_headers(&bytes, 16).unwrap();
        headers.iter().map(|h| h.iter().map(|a| String::from_utf8_lossy(a.name).into_owned()).collect()).collect()
    }

    #[test]
    fn single_part_headers_have_no_name_type_or_chunk_count_and_are_sorted() {
        let (_dir, path) = scratch("single.exr");
        write_exr(&path, &layered(), &ExrOptions::default()).unwrap();
        let names = names_in_header(&path);
        assert_eq!(names.len(), 1);
        for absent in ["name", "type", "chunkCount"] {
            assert!(!names[0].iter().any(|n| n == absent), "{absent} in {names:?}");
        }
        let mut sorted = names[0].clone();
        sorted.sort();
        assert_eq!(names[0], sorted);
        let required = ["channels", "compression", "dataWindow", "displayWindow", "lineOrder"];
        assert!(required.iter().all(|r| names[0].iter().any(|n| n == r)), "{names:?}");
    }

    #[test]
    fn multi_part_headers_name_each_part_after_its_layer() {
        let (_dir, path) = scratch("named.exr");
        write_exr(&path, &layered(), &ExrOptions { multi_part: true, ..ExrOptions::default() }).unwrap();
        let meta = MetaData::read_from_file(&path, true).unwrap();
        let parts: Vec<String> =
            meta.headers.iter().map(|h| h.own_attributes.layer_name.as_ref().unwrap().to_string()).collect();
        assert_eq!(parts, ["rgba", "direct", "shadow", "N"]);
        let direct: Vec<String> = meta.headers[1].channels.list.iter().map(|c| c.name.to_string()).collect();
        assert_eq!(direct, ["direct.B", "direct.G", "direct.R"]);
        for names in names_in_header(&path) {
            assert!(["name", "type", "chunkCount"].iter().all(|r| names.iter().any(|n| n == r)), "{names:?}");
        }
    }

    #[test]
    fn typed_attributes_and_unicode_text_read_back() {
        let (_dir, path) = scratch("typed.exr");
        let m: [f32; 16] = std::array::from_fn(|i| i as f32 * 0.5);
        let attributes = vec![
            ("raytracer/job".to_string(), ExrValue::from("日本")),
            ("raytracer/scene".to_string(), ExrValue::from("場景.txt")),
            ("raytracer/bounces".to_string(), ExrValue::Int(5)),
            ("raytracer/weight".to_string(), ExrValue::Float(0.01)),
            ("raytracer/seconds".to_string(), ExrValue::Double(1.5)),
            ("worldToCamera".to_string(), ExrValue::M44f(m)),
            ("raytracer/v".to_string(), ExrValue::V3f([1.0, 2.0, 3.0])),
        ];
        write_exr(&path, &layered(), &ExrOptions { attributes, ..ExrOptions::default() }).unwrap();
        let back = crate::load(&path).unwrap();
        let get = |k: &str| back.attributes.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone()).unwrap();
        assert_eq!(get("raytracer/job"), "日本");
        assert_eq!(get("raytracer/scene"), "場景.txt");
        assert_eq!(get("raytracer/bounces"), "5");
        assert_eq!(get("raytracer/weight"), "0.01");
        assert_eq!(get("raytracer/v"), "(1, 2, 3)");
        let meta = MetaData::read_from_file(&path, true).unwrap();
        let matrix = meta.headers[0].own_attributes.world_to_camera.unwrap();
        assert_eq!(matrix.to_vec(), m.to_vec());
    }

    #[test]
    fn a_late_value_fills_its_placeholder_in_every_part() {
        // A render time known only at the end: a placeholder at create, its value at
        // finish, in every part of a multi-part file; a value of another type or size,
        // or for an attribute the header lacks, is refused.
        for multi_part in [false, true] {
            let (_dir, path) = scratch(&format!("late-{multi_part}.exr"));
            let image = layered();
            let channels: Vec<StreamChannel> = (image.channels.iter().enumerate())
                .map(|(i, c)| StreamChannel { name: c.name.clone(), sample: ExrSample::Float, plane: i, component: 0 })
                .collect();
            let attributes = vec![("raytracer/render_time".to_string(), ExrValue::Float(0.0))];
            let options = ExrOptions { multi_part, attributes, ..ExrOptions::default() };
            let planes = vec![1; channels.len()];
            let mut stream = ExrStream::create(&path, image.width, image.height, channels, planes, &options).unwrap();
            for wrong in [ExrValue::Double(2.5), ExrValue::from("2.5")] {
                let err = stream.set_attribute("raytracer/render_time", &wrong).unwrap_err().to_string();
                assert!(err.contains("the header holds a float of 4 bytes"), "{err}");
            }
            let err = stream.set_attribute("raytracer/nosuch", &ExrValue::Float(1.0)).unwrap_err().to_string();
            assert!(err.contains("no such attribute"), "{err}");
            let data: Vec<&[f32]> = image.channels.iter().map(|c| c.data.as_slice()).collect();
            stream.push_rows(0, &data).unwrap();
            stream.set_attribute("raytracer/render_time", &ExrValue::Float(2.5)).unwrap();
            stream.finish().unwrap();
            let meta = MetaData::read_from_file(&path, true).unwrap();
            assert_eq!(meta.headers.len(), if multi_part { 4 } else { 1 });
            for header in &meta.headers {
                let value = header.own_attributes.other.get(&Text::from("raytracer/render_time"));
                assert_eq!(value, Some(&AttributeValue::F32(2.5)), "multi_part {multi_part}");
            }
            let back = crate::load(&path).unwrap();
            for c in &image.channels {
                assert_eq!(back.channel(&c.name), Some(c.data.as_slice()), "{}: the pixels are untouched", c.name);
            }
        }
    }

    #[test]
    fn nul_in_text_is_a_write_error_and_nothing_is_left() {
        let (_dir, path) = scratch("nul.exr");
        let attributes = vec![("raytracer/job".to_string(), ExrValue::from("a\0b"))];
        let err = write_exr(&path, &layered(), &ExrOptions { attributes, ..ExrOptions::default() }).unwrap_err();
        assert!(matches!(err, Error::Write { .. }) && err.to_string().contains("NUL"), "{err}");
        assert!(!path.exists());
    }

    #[test]
    fn the_same_image_gives_the_same_bytes() {
        let ((_a_dir, a), (_b_dir, b)) = (scratch("same-a.exr"), scratch("same-b.exr"));
        let attributes = |rev: bool| {
            let mut v: Vec<(String, ExrValue)> = (0..20).map(|i| (format!("k{i}"), ExrValue::Int(i))).collect();
            if rev {
                v.reverse();
            }
            ExrOptions { attributes: v, ..ExrOptions::default() }
        };
        write_exr(&a, &layered(), &attributes(false)).unwrap();
        write_exr(&b, &layered(), &attributes(true)).unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    }

    /// A valid 2×2 file whose data and display windows are then patched to claim
    /// `w × h`: the 542-byte bomb.
    fn bomb(name: &str, w: i32, h: i32, channels: usize) -> (tempfile::TempDir, std::path::PathBuf) {
        let (dir, path) = scratch(name);
        let mut image = Image::new(2, 2);
        for c in 0..channels {
            image.push_channel(format!("c{c}"), SampleType::F16, vec![0.5; 4]).unwrap();
        }
        write_exr(&path, &image, &ExrOptions::default()).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        let window: Vec<u8> = [0, 0, w - 1, h - 1].iter().flat_map(|v: &i32| v.to_le_bytes()).collect();
        for key in [&b"dataWindow\0box2i\0"[..], b"displayWindow\0box2i\0"] {
            let at = bytes.windows(key.len()).position(|x| x == key).unwrap() + key.len() + 4;
            bytes[at..at + 16].copy_from_slice(&window);
        }
        std::fs::write(&path, bytes).unwrap();
        (dir, path)
    }

    #[test]
    fn windows_claiming_huge_sizes_are_refused_before_allocating() {
        let err = crate::load(&bomb("bomb.exr", 100_000, 100_000, 1).1).unwrap_err();
        assert!(err.is_unreadable_input(), "{err:?}");
        let text = err.to_string();
        assert!(text.contains("100000 x 100000") && text.contains("limit"), "{text}");
        // Within the pixel limit but with blocks the file cannot hold.
        let err = crate::load(&bomb("blocks.exr", 16_000, 16_000, 1).1).unwrap_err().to_string();
        assert!(err.contains("1000 blocks") && err.contains("cannot hold"), "{err}");
        // Each part within the pixel limit, all channels together past the memory limit.
        let err = crate::load(&bomb("samples.exr", 16_384, 16_384, 5).1).unwrap_err().to_string();
        assert!(err.contains("decoding needs 5368709120 bytes (5.0 GiB); the limit is 4294967296"), "{err}");
    }

    /// Bands in any order and of any height give the bytes of one whole write.
    #[test]
    fn streamed_bands_in_any_order_give_the_bytes_of_a_whole_write() {
        use crate::{ExrSample, ExrStream, StreamChannel};
        let (w, h) = (7, 45);
        let mut image = Image::new(w, h);
        let values = |k: usize| (0..w * h).map(|i| ((i * k) % 97) as f32 * 0.03).collect::<Vec<f32>>();
        for (k, name) in ["R", "G", "B", "direct.R"].iter().enumerate() {
            image.push_channel(*name, SampleType::F16, values(k + 1)).unwrap();
        }
        for compression in [ExrCompression::Zip, ExrCompression::Zips, ExrCompression::Piz, ExrCompression::Rle] {
            for multi_part in [false, true] {
                let options = ExrOptions { compression, multi_part, ..ExrOptions::default() };
                let (_whole_dir, whole) = scratch("whole.exr");
                write_exr(&whole, &image, &options).unwrap();
                let channels = image
                    .channels
                    .iter()
                    .enumerate()
                    .map(|(i, c)| StreamChannel {
                        name: c.name.clone(),
                        sample: ExrSample::Half,
                        plane: 0,
                        component: i,
                    })
                    .collect();
                let (_streamed_dir, streamed) = scratch("streamed.exr");
                let mut stream = ExrStream::create(&streamed, w, h, channels, vec![4], &options).unwrap();
                // Interleaved rows of all four channels, handed in out of order.
                for (y0, y1) in [(20, 33), (0, 5), (33, 45), (5, 20)] {
                    let band: Vec<f32> =
                        (y0 * w..y1 * w).flat_map(|i| image.channels.iter().map(move |c| c.data[i])).collect();
                    stream.push_rows(y0, &[&band]).unwrap();
                }
                stream.finish().unwrap();
                let same = std::fs::read(&whole).unwrap() == std::fs::read(&streamed).unwrap();
                assert!(same, "{compression:?} multi_part={multi_part}");
            }
        }
    }

    #[test]
    fn a_stream_missing_rows_is_an_error_and_leaves_no_file() {
        use crate::{ExrSample, ExrStream, StreamChannel};
        let (_dir, path) = scratch("short.exr");
        let channels = vec![StreamChannel { name: "Y".into(), sample: ExrSample::Float, plane: 0, component: 0 }];
        let mut stream = ExrStream::create(&path, 4, 40, channels, vec![1], &ExrOptions::default()).unwrap();
        stream.push_rows(0, &[&[0.0; 4 * 16]]).unwrap();
        assert!(stream.push_rows(0, &[&[0.0; 4 * 16]]).unwrap_err().to_string().contains("already written"));
        assert!(stream.push_rows(30, &[&[0.0; 4 * 16]]).unwrap_err().to_string().contains("outside the image"));
        let err = stream.finish().unwrap_err().to_string();
        assert!(err.contains("rows from 16 on were never handed in"), "{err}");
        assert!(!path.exists());
        let dir = path.parent().unwrap();
        let temporaries = std::fs::read_dir(dir).unwrap().filter(|e| {
            let name = e.as_ref().unwrap().file_name();
            name.to_string_lossy().starts_with(".short.exr")
        });
        assert_eq!(temporaries.count(), 0);
    }
}
