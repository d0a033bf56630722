//! The yard page: `planner yard serve` serves it over HTTP (loopback unless told), for the
//! office's screen and a tablet in the yard. One HTML page that reads the status at
//! `/api/status` and follows it live as server-sent events at `/events`; each run's documents
//! (its report first) from the database at `/runs/<run_id>/<name>`.

use crate::YardError;
use crate::db::Db;
use crate::office::Status;
use axum::extract::{Path, State};
use axum::http::{StatusCode, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use futures::Stream;
use std::convert::Infallible;
use std::net::SocketAddr;
use tokio::sync::watch;

const PAGE: &str = include_str!("page.html");

#[derive(Clone)]
struct Shared {
    db: Db,
    status: watch::Receiver<Option<Status>>,
}

/// Starts the page's server; returns the address it listens on.
pub async fn serve(
    addr: SocketAddr,
    db: Db,
    status: watch::Receiver<Option<Status>>,
) -> Result<SocketAddr, YardError> {
    let app = axum::Router::new()
        .route("/", get(|| async { Html(PAGE) }))
        .route("/api/status", get(status_json))
        .route("/events", get(events))
        .route("/runs/{run}/{name}", get(document))
        .with_state(Shared { db, status });
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .map_err(|e| YardError::Network(format!("the yard page cannot listen on {addr}: {e}")))?;
    let bound = listener
        .local_addr()
        .map_err(|e| YardError::Network(e.to_string()))?;
    tokio::spawn(async move {
        if let Err(e) = axum::serve(listener, app).await {
            eprintln!("yard page: {e}");
        }
    });
    Ok(bound)
}

async fn status_json(State(s): State<Shared>) -> Response {
    let body = serde_json::to_string(&*s.status.borrow()).unwrap_or_default();
    ([(header::CONTENT_TYPE, "application/json")], body).into_response()
}

async fn events(State(s): State<Shared>) -> Sse<impl Stream<Item = Result<Event, Infallible>>> {
    let mut rx = s.status;
    let stream = async_stream(move |tx| async move {
        loop {
            let text = serde_json::to_string(&*rx.borrow_and_update()).unwrap_or_default();
            if tx
                .send(Ok(Event::default().event("status").data(text)))
                .await
                .is_err()
            {
                break;
            }
            if rx.changed().await.is_err() {
                break;
            }
        }
    });
    Sse::new(stream).keep_alive(KeepAlive::default())
}

/// A stream fed by a task through a channel (what the page's live updates are made of).
fn async_stream<F, Fut>(f: F) -> impl Stream<Item = Result<Event, Infallible>>
where
    F: FnOnce(tokio::sync::mpsc::Sender<Result<Event, Infallible>>) -> Fut,
    Fut: std::future::Future<Output = ()> + Send + 'static,
{
    let (tx, mut rx) = tokio::sync::mpsc::channel(4);
    tokio::spawn(f(tx));
    futures::stream::poll_fn(move |cx| rx.poll_recv(cx))
}

async fn document(State(s): State<Shared>, Path((run, name)): Path<(String, String)>) -> Response {
    let kind = match name.rsplit('.').next() {
        Some("html") => "text/html; charset=utf-8",
        Some("json") => "application/json",
        Some("jsonl") | Some("csv") | Some("yaml") | Some("txt") => "text/plain; charset=utf-8",
        Some("svg") => "image/svg+xml",
        _ => "application/octet-stream",
    };
    match s.db.document(&run, &name).await {
        Ok(Some(bytes)) => ([(header::CONTENT_TYPE, kind)], bytes).into_response(),
        Ok(None) => (
            StatusCode::NOT_FOUND,
            format!("{run}/{name}: no such document"),
        )
            .into_response(),
        Err(e) => (StatusCode::INTERNAL_SERVER_ERROR, e.to_string()).into_response(),
    }
}
