//! Robust reading, as a property test (cargo-fuzz needs a nightly toolchain, not available
//! here): random bytes, truncations and bit flips of real files fed to both readers (the
//! memory-mapped map reader and the sequential stream reader) must give an error or a valid
//! map (one that searches exactly like a brute-force scan), never a panic, a hang or an
//! allocation beyond one chunk.

use glam::Vec3;
use photon_map::{
    Contents, Header, NearestPhotons, Photon, PhotonMap, StreamInfo, StreamWriter, TreeLayout,
    balance, brute_force, build_unbalanced, read_stream, write_map,
};
use proptest::prelude::*;

fn photons(n: usize) -> Vec<Photon> {
    (0..n)
        .map(|i| {
            let h = (i as u32).wrapping_mul(2_654_435_761);
            let p = Vec3::new(
                (h % 997) as f32 * 0.004 - 2.0,
                0.0,
                ((h >> 12) % 991) as f32 * 0.004 - 2.0,
            );
            Photon::new(p, Vec3::splat(0.5), Vec3::Y)
        })
        .collect()
}

fn header(layout: Contents, ps: &[Photon]) -> Header {
    let info = StreamInfo {
        scene_hash: 5,
        seed: 1,
        shard: (0, 1),
        tool: "t".into(),
    };
    let mut h = Header::from_info(&info, layout);
    h.photons_stored = ps.len() as u64;
    h.photons_emitted = ps.len() as u64;
    let mut b: Option<[[f32; 3]; 2]> = None;
    for p in ps {
        let x = p.position;
        b = Some(match b {
            None => [x, x],
            Some([lo, hi]) => [
                std::array::from_fn(|k| lo[k].min(x[k])),
                std::array::from_fn(|k| hi[k].max(x[k])),
            ],
        });
    }
    h.bounds = b;
    h
}

static SAMPLES: std::sync::LazyLock<Vec<Vec<u8>>> = std::sync::LazyLock::new(make_samples);

fn samples() -> &'static [Vec<u8>] {
    &SAMPLES
}

fn make_samples() -> Vec<Vec<u8>> {
    let mut ps = photons(300);
    balance(&mut ps);
    let balanced = write_map(
        Vec::new(),
        &header(Contents::Map(TreeLayout::Heap), &ps),
        &ps,
        None,
    )
    .unwrap();
    let mut ps = photons(300);
    let links = build_unbalanced(&mut ps);
    let unbalanced = write_map(
        Vec::new(),
        &header(Contents::Map(TreeLayout::ArrivalOrder), &ps),
        &ps,
        Some(&links),
    )
    .unwrap();
    let mut ps = photons(300);
    photon_map::balance_bucketed(&mut ps, 8);
    let mut h = header(Contents::Map(TreeLayout::Bucketed), &ps);
    h.bucket = 8;
    let bucketed = write_map(Vec::new(), &h, &ps, None).unwrap();
    let info = StreamInfo {
        scene_hash: 5,
        seed: 1,
        shard: (0, 1),
        tool: "t".into(),
    };
    let mut w = StreamWriter::new(Vec::new(), info).unwrap();
    w.push_all(&photons(5000)).unwrap();
    let stream = w.finish(9000).unwrap();
    vec![balanced, unbalanced, stream, bucketed]
}

/// Feeds `bytes` to both readers; whatever opens must be a consistent map.
fn check(bytes: &[u8]) {
    if let Ok(map) = PhotonMap::from_bytes(bytes, "fuzz.pm") {
        assert_eq!(map.len() as u64, map.header().photons_stored);
        let mut np = NearestPhotons::new(8);
        for q in [[0.0f32, 0.0, 0.0], [1.0, 0.0, -1.5]] {
            map.locate(Vec3::from_array(q), 0.3, &mut np);
            let mut got = np.distances2().to_vec();
            got.sort_by(f32::total_cmp);
            let want: Vec<f32> = brute_force(map.photons(), q, 0.3, 8)
                .iter()
                .map(|w| w.0)
                .collect();
            assert_eq!(got, want);
        }
        for p in map.photons() {
            assert!(p.position().is_finite() && p.power().is_finite());
        }
    }
    if let Ok((h, ps)) = read_stream(bytes, "fuzz.pm") {
        assert_eq!(h.photons_stored, ps.len() as u64);
        assert!(ps.iter().all(|p| p.position().is_finite()));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..2000)) {
        check(&bytes);
        // Random bytes behind a valid magic and version get further into the parser.
        let mut b = b"PHOTMAP\0\x01\0\0\0".to_vec();
        b.extend_from_slice(&bytes);
        check(&b);
    }

    #[test]
    fn truncations(which in 0usize..4, cut in any::<prop::sample::Index>()) {
        let s = &samples()[which];
        let cut = cut.index(s.len());
        check(&s[..cut]);
        prop_assert!(PhotonMap::from_bytes(&s[..cut], "t").is_err());
        prop_assert!(read_stream(&s[..cut], "t").is_err());
    }

    #[test]
    fn bit_flips(which in 0usize..4, flips in prop::collection::vec((any::<prop::sample::Index>(), 0u8..8), 1..4)) {
        let mut s = samples()[which].clone();
        for (i, bit) in flips {
            let i = i.index(s.len());
            s[i] ^= 1 << bit;
        }
        check(&s);
    }

    #[test]
    fn overwritten_words(which in 0usize..4, at in any::<prop::sample::Index>(), word in prop_oneof![Just(u32::MAX), Just(0u32), Just(0x7fc0_0000), any::<u32>()]) {
        // Large counts, zero counts and NaNs dropped anywhere.
        let mut s = samples()[which].clone();
        let i = at.index(s.len().saturating_sub(4));
        s[i..i + 4].copy_from_slice(&word.to_le_bytes());
        check(&s);
    }
}
