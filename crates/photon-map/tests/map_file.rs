//! Map files end to end: write, open (memory-mapped), search; and every way a file can be
//! broken gives one clear error, never a panic.

use glam::Vec3;
use photon_map::{
    Contents, Header, NearestPhotons, Photon, PhotonMap, StreamInfo, StreamWriter, TreeLayout,
    balance, brute_force, build_unbalanced, read_stream, write_map,
};

fn photons(n: usize, seed: u32) -> Vec<Photon> {
    let mut s = seed.wrapping_mul(747_796_405).wrapping_add(1);
    let mut rnd = move || {
        s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (s >> 8) as f32 / (1u32 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let p = Vec3::new(rnd() * 4.0 - 2.0, 0.0, rnd() * 4.0 - 2.0);
            Photon::new(p, Vec3::new(rnd(), rnd(), rnd()), Vec3::new(0.0, 1.0, 0.0))
        })
        .collect()
}

fn header(layout: Contents, ps: &[Photon]) -> Header {
    let info = StreamInfo {
        scene_hash: 0xfeed,
        seed: 3,
        shard: (0, 1),
        tool: "test".into(),
    };
    let mut h = Header::from_info(&info, layout);
    h.photons_stored = ps.len() as u64;
    h.photons_emitted = 2 * ps.len() as u64 + 1;
    h.bounds = ps.iter().fold(None, |b: Option<[[f32; 3]; 2]>, p| {
        let x = p.position;
        Some(match b {
            None => [x, x],
            Some([lo, hi]) => [
                [lo[0].min(x[0]), lo[1].min(x[1]), lo[2].min(x[2])],
                [hi[0].max(x[0]), hi[1].max(x[1]), hi[2].max(x[2])],
            ],
        })
    });
    h
}

pub fn balanced_file(n: usize) -> Vec<u8> {
    let mut ps = photons(n, 1);
    balance(&mut ps);
    write_map(
        Vec::new(),
        &header(Contents::Map(TreeLayout::Heap), &ps),
        &ps,
        None,
    )
    .unwrap()
}

pub fn bucketed_file(n: usize) -> Vec<u8> {
    let mut ps = photons(n, 3);
    photon_map::balance_bucketed(&mut ps, 8);
    let mut h = header(Contents::Map(TreeLayout::Bucketed), &ps);
    h.bucket = 8;
    write_map(Vec::new(), &h, &ps, None).unwrap()
}

pub fn unbalanced_file(n: usize) -> Vec<u8> {
    let mut ps = photons(n, 2);
    let links = build_unbalanced(&mut ps);
    write_map(
        Vec::new(),
        &header(Contents::Map(TreeLayout::ArrivalOrder), &ps),
        &ps,
        Some(&links),
    )
    .unwrap()
}

fn assert_searches_exactly(map: &PhotonMap) {
    let mut np = NearestPhotons::new(20);
    for q in [[0.0, 0.0, 0.0], [1.9, 0.1, -1.9], [5.0, 0.0, 5.0]] {
        map.locate(Vec3::from_array(q), 0.5, &mut np);
        let want = brute_force(map.photons(), q, 0.5, 20);
        let mut got = np.distances2().to_vec();
        got.sort_by(f32::total_cmp);
        assert_eq!(got, want.iter().map(|w| w.0).collect::<Vec<_>>());
    }
}

#[test]
fn balanced_and_unbalanced_files_open_and_search() {
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes, layout) in [
        ("b.pm", balanced_file(5000), Contents::Map(TreeLayout::Heap)),
        (
            "u.pm",
            unbalanced_file(5000),
            Contents::Map(TreeLayout::ArrivalOrder),
        ),
        (
            "k.pm",
            bucketed_file(5000),
            Contents::Map(TreeLayout::Bucketed),
        ),
        (
            "k1.pm",
            bucketed_file(3),
            Contents::Map(TreeLayout::Bucketed),
        ),
        ("e.pm", balanced_file(0), Contents::Map(TreeLayout::Heap)),
        ("one.pm", balanced_file(1), Contents::Map(TreeLayout::Heap)),
    ] {
        let path = dir.path().join(name);
        std::fs::write(&path, &bytes).unwrap();
        let map = PhotonMap::open(&path).unwrap();
        assert_eq!(Contents::Map(map.layout()), layout);
        assert_eq!(map.header().scene_hash, 0xfeed);
        assert_eq!(map.power_scale(), 1.0 / map.header().photons_emitted as f32);
        assert_searches_exactly(&map);
        // A map read sequentially gives the same photons.
        let (h, ps) = read_stream(&bytes[..], name).unwrap();
        assert_eq!(&h, map.header());
        assert_eq!(ps, map.photons());
    }
}

fn open_err(bytes: &[u8]) -> String {
    match PhotonMap::from_bytes(bytes, "broken.pm") {
        Ok(_) => panic!("opened a broken map"),
        Err(e) => {
            let s = e.to_string();
            assert!(s.contains("broken.pm"), "{s}");
            assert!(!s.contains('\n'), "{s}");
            s
        }
    }
}

#[test]
fn broken_maps_give_clear_errors() {
    let good = balanced_file(100);
    let body = good.len() - 100 * 20 - 8;
    assert!(open_err(&good[..good.len() - 1]).contains("truncated"));
    assert!(open_err(&good[..3]).contains("too short"));
    assert!(open_err(&[]).contains("empty"));
    let mut b = good.clone();
    b.extend_from_slice(&[0; 20]);
    assert!(open_err(&b).contains("unexpected bytes"));
    let mut b = good.clone();
    b[1] ^= 1;
    assert!(open_err(&b).contains("wrong magic"));
    let mut b = good.clone();
    b[8..12].copy_from_slice(&7u32.to_le_bytes());
    assert!(open_err(&b).contains("newer"));
    let mut b = good.clone();
    b[body..body + 4].copy_from_slice(&f32::INFINITY.to_le_bytes());
    assert!(open_err(&b).contains("photon 0 has a non-finite position"));
    // Two records swapped: the kd-tree invariant is violated.
    let mut b = good.clone();
    let (r1, r2) = (body, body + 20 * 60);
    let tmp: Vec<u8> = b[r1..r1 + 20].to_vec();
    b.copy_within(r2..r2 + 20, r1);
    b[r2..r2 + 20].copy_from_slice(&tmp);
    assert!(open_err(&b).contains("corrupt kd-tree"), "{}", open_err(&b));
    let good = bucketed_file(100);
    let mut b = good.clone();
    let body = good.len() - 100 * 20 - 8;
    let (r1, r2) = (body, body + 20 * 99);
    let tmp: Vec<u8> = b[r1..r1 + 20].to_vec();
    b.copy_within(r2..r2 + 20, r1);
    b[r2..r2 + 20].copy_from_slice(&tmp);
    assert!(open_err(&b).contains("corrupt kd-tree"), "{}", open_err(&b));
    // A header that claims 1e15 photons: an error, not an allocation.
    let mut ps = photons(3, 9);
    balance(&mut ps);
    let mut h = header(Contents::Map(TreeLayout::Heap), &ps);
    let bytes = write_map(Vec::new(), &h, &ps, None).unwrap();
    let records = &bytes[bytes.len() - 3 * 20 - 8..];
    h.photons_stored = 1_000_000_000_000_000;
    let e = open_err(&with_header(&h, records));
    assert!(e.contains("1000000000000000 photons"), "{e}");
    h.photons_stored = 1_000_000;
    let e = open_err(&with_header(&h, records));
    assert!(e.contains("truncated: header says 1000000 photons"), "{e}");
    h.photons_stored = 3;
    assert!(PhotonMap::from_bytes(&with_header(&h, records), "ok.pm").is_ok());
    // A stream is not a map.
    let mut w = StreamWriter::new(
        Vec::new(),
        StreamInfo {
            scene_hash: 1,
            seed: 0,
            shard: (0, 1),
            tool: String::new(),
        },
    )
    .unwrap();
    w.push_all(&ps).unwrap();
    let s = w.finish(3).unwrap();
    assert!(open_err(&s).contains("photon-balance"));
}

/// A file with header `h` (encoded as the writer does) followed by `body`.
fn with_header(h: &Header, body: &[u8]) -> Vec<u8> {
    let hb = rmp_serde::to_vec_named(h).unwrap();
    let mut out = b"PHOTMAP\0".to_vec();
    out.extend_from_slice(&1u32.to_le_bytes());
    out.extend_from_slice(&(hb.len() as u32).to_le_bytes());
    out.extend_from_slice(&hb);
    while !out.len().is_multiple_of(4) {
        out.push(0);
    }
    out.extend_from_slice(body);
    out
}
