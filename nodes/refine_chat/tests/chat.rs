//! ChatRefiner against a loopback HTTP/1.1 server (127.0.0.1 only) that answers
//! `POST /v1/chat/completions` with recorded chat-completion bodies: a good answer, a
//! fenced one, malformed JSON, a closest prompt not in the history, HTTP 500 and a hang.
//! The fallback is the real embedded refiner (needs the text encoder).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use refine_chat::{ChatConfig, ChatRefiner, EmbeddedRefiner, Refiner};

/// One scripted reply.
#[derive(Clone)]
enum Reply {
    /// 200 with a chat completion whose message content is this.
    Content(String),
    /// This status with a small error body.
    Status(u16),
    /// Accept, read the request, then say nothing for this long.
    Hang(Duration),
}

/// A request as the server saw it.
#[derive(Debug, Clone)]
struct Seen {
    request_line: String,
    headers: Vec<(String, String)>,
    body: serde_json::Value,
}

impl Seen {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }
}

fn completion(content: &str) -> String {
    serde_json::json!({
        "id": "chatcmpl-test",
        "object": "chat.completion",
        "created": 1700000000,
        "model": "test-model",
        "choices": [{
            "index": 0,
            "message": {"role": "assistant", "content": content},
            "finish_reason": "stop"
        }],
        "usage": {"prompt_tokens": 100, "completion_tokens": 30, "total_tokens": 130}
    })
    .to_string()
}

fn read_request(s: &mut TcpStream) -> Option<Seen> {
    let mut r = BufReader::new(s.try_clone().ok()?);
    let mut request_line = String::new();
    r.read_line(&mut request_line).ok()?;
    let mut headers = Vec::new();
    loop {
        let mut l = String::new();
        r.read_line(&mut l).ok()?;
        let l = l.trim_end();
        if l.is_empty() {
            break;
        }
        let (k, v) = l.split_once(':')?;
        headers.push((k.trim().to_string(), v.trim().to_string()));
    }
    let len: usize = headers
        .iter()
        .find(|(k, _)| k.eq_ignore_ascii_case("content-length"))
        .and_then(|(_, v)| v.parse().ok())
        .expect("the client sends Content-Length");
    let mut body = vec![0u8; len];
    r.read_exact(&mut body).ok()?;
    Some(Seen {
        request_line: request_line.trim_end().to_string(),
        headers,
        body: serde_json::from_slice(&body).expect("the request body is JSON"),
    })
}

/// Serves `script` (one reply per connection, the last one repeated).
fn serve(script: Vec<Reply>) -> (String, Arc<Mutex<Vec<Seen>>>) {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap();
    let seen = Arc::new(Mutex::new(Vec::new()));
    let log = seen.clone();
    std::thread::spawn(move || {
        for (i, conn) in l.incoming().enumerate() {
            let Ok(mut s) = conn else { continue };
            let Some(req) = read_request(&mut s) else {
                continue;
            };
            log.lock().unwrap().push(req);
            let reply = script[i.min(script.len() - 1)].clone();
            let (status, body) = match reply {
                Reply::Content(c) => (200, completion(&c)),
                Reply::Status(code) => (code, r#"{"error": {"message": "boom"}}"#.to_string()),
                Reply::Hang(d) => {
                    std::thread::spawn(move || {
                        std::thread::sleep(d);
                        drop(s);
                    });
                    continue;
                }
            };
            let _ = write!(
                s,
                "HTTP/1.1 {status} X\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
                body.len()
            );
            let _ = s.flush();
        }
    });
    (format!("http://{addr}/v1"), seen)
}

fn refiner(base_url: &str, timeout: Duration, retries: u32) -> ChatRefiner {
    let config = ChatConfig {
        base_url: base_url.to_string(),
        model: "test-model".into(),
        api_key: Some("test-key".into()),
        timeout,
        max_retries: retries,
    };
    ChatRefiner::new(config, Some(EmbeddedRefiner::load_default().unwrap()))
}

const HISTORY: &[&str] = &["walk forward", "stand still and raise your right hand"];

fn history() -> Vec<String> {
    HISTORY.iter().map(|s| s.to_string()).collect()
}

const GOOD: &str = r#"{"prompt": "a person walks forward slowly", "closest_prompt_in_history": "walk forward", "motion_history": ["walk forward", "stand still and raise your right hand", "a person walks forward slowly"]}"#;

#[test]
fn good_answer_and_request_shape() {
    let (url, seen) = serve(vec![Reply::Content(GOOD.into())]);
    let mut r = refiner(&url, Duration::from_secs(10), 0);
    let a = r
        .refine(Some("walk forward"), "slow down", &history())
        .unwrap();
    assert_eq!(a.prompt, "a person walks forward slowly");
    assert_eq!(a.closest_prompt_in_history.as_deref(), Some("walk forward"));
    assert_eq!(a.backend, "openai");
    assert_eq!(a.motion_history.len(), 3);
    let seen = seen.lock().unwrap();
    assert_eq!(seen.len(), 1);
    let q = &seen[0];
    assert_eq!(q.request_line, "POST /v1/chat/completions HTTP/1.1");
    assert_eq!(q.header("authorization"), Some("Bearer test-key"));
    assert!(
        q.header("content-type")
            .unwrap()
            .starts_with("application/json")
    );
    assert_eq!(q.body["model"], "test-model");
    let msgs = q.body["messages"].as_array().unwrap();
    assert_eq!(msgs.len(), 2);
    assert_eq!(msgs[0]["role"], "system");
    assert!(
        msgs[0]["content"]
            .as_str()
            .unwrap()
            .contains("closest_prompt_in_history")
    );
    assert_eq!(msgs[1]["role"], "user");
    let user: serde_json::Value =
        serde_json::from_str(msgs[1]["content"].as_str().unwrap()).unwrap();
    assert_eq!(user["command"], "slow down");
    assert_eq!(user["current_prompt"], "walk forward");
    assert_eq!(user["motion_history"][1], HISTORY[1]);
}

#[test]
fn fenced_answer() {
    let (url, _) = serve(vec![Reply::Content(format!(
        "Sure! Here is the answer:\n```json\n{GOOD}\n```"
    ))]);
    let mut r = refiner(&url, Duration::from_secs(10), 0);
    let a = r
        .refine(Some("walk forward"), "slow down", &history())
        .unwrap();
    assert_eq!(a.backend, "openai");
    assert_eq!(a.prompt, "a person walks forward slowly");
}

#[test]
fn malformed_then_good_is_retried() {
    let (url, seen) = serve(vec![
        Reply::Content(
            r#"{"prompt": "a person walks forward slowly", "closest_prompt_in_history": "#.into(),
        ),
        Reply::Content(GOOD.into()),
    ]);
    let mut r = refiner(&url, Duration::from_secs(10), 1);
    let a = r
        .refine(Some("walk forward"), "slow down", &history())
        .unwrap();
    assert_eq!(a.backend, "openai");
    assert_eq!(seen.lock().unwrap().len(), 2);
}

#[test]
fn closest_not_in_history_falls_back() {
    let bad = r#"{"prompt": "a person hops forward", "closest_prompt_in_history": "hop forward", "motion_history": ["hop forward", "a person hops forward"]}"#;
    let (url, seen) = serve(vec![Reply::Content(bad.into())]);
    let mut r = refiner(&url, Duration::from_secs(10), 1);
    let a = r.refine(None, "hop forward", &history()).unwrap();
    assert_eq!(seen.lock().unwrap().len(), 2, "one retry");
    assert!(a.backend.starts_with("embedded (fallback"), "{}", a.backend);
    assert!(
        a.backend.contains("not in the motion history"),
        "{}",
        a.backend
    );
    assert_eq!(a.prompt, "a person hops forward");
    assert_eq!(a.closest_prompt_in_history, None);
}

#[test]
fn server_error_falls_back() {
    let (url, seen) = serve(vec![Reply::Status(500)]);
    let mut r = refiner(&url, Duration::from_secs(10), 2);
    let a = r
        .refine(Some("walk forward"), "slow down", &history())
        .unwrap();
    assert_eq!(seen.lock().unwrap().len(), 3, "1 + 2 retries");
    assert!(a.backend.contains("HTTP 500"), "{}", a.backend);
    assert_eq!(a.prompt, "a person walks forward slowly");
    assert_eq!(a.closest_prompt_in_history.as_deref(), Some("walk forward"));
}

#[test]
fn hang_times_out_and_falls_back() {
    let (url, _) = serve(vec![Reply::Hang(Duration::from_secs(20))]);
    let mut r = refiner(&url, Duration::from_millis(500), 1);
    let t = Instant::now();
    let a = r.refine(None, "wave to a friend", &history()).unwrap();
    let took = t.elapsed();
    assert!(took < Duration::from_secs(8), "took {took:?}");
    assert!(a.backend.starts_with("embedded (fallback"), "{}", a.backend);
    assert_eq!(a.prompt, "a person waves to a friend with the right hand");
    assert_eq!(a.closest_prompt_in_history.as_deref(), Some(HISTORY[1]));
}

#[test]
fn without_fallback_errors_are_errors() {
    let (url, _) = serve(vec![Reply::Status(503)]);
    let config = ChatConfig {
        base_url: url,
        model: "m".into(),
        api_key: None,
        timeout: Duration::from_secs(5),
        max_retries: 0,
    };
    let mut r = ChatRefiner::new(config, None);
    let e = r
        .refine(None, "walk forward", &history())
        .unwrap_err()
        .to_string();
    assert!(e.contains("HTTP 503"), "{e}");
    assert!(r.refine(None, "   ", &history()).is_err());
}
